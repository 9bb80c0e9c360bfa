"""The fusion is exact for a linear-Gaussian model: it equals the joint least squares of all modules."""
import numpy as np

from triadcal.estimator.multi.fusion import LEVEL_ROW, STAND, ModuleEstimate, StandKnowledge, fuse

N_OWN = 4
PRIOR_SIGMA = np.array([0.5, 0.4, 0.8] + [1.0] * N_OWN)   # stand first, as in the dynamic layout
LEVEL = (0.3, 0.2)


def _module_posterior(A, y, prior_mean):
    """Module i alone: its data, its prior centred at prior_mean and the level reading."""
    h = np.zeros(A.shape[1])
    h[STAND] = LEVEL_ROW
    info = A.T @ A + np.diag(PRIOR_SIGMA**-2.0) + np.outer(h, h) / LEVEL[1] ** 2
    vector = A.T @ y + prior_mean * PRIOR_SIGMA**-2.0 + h * LEVEL[0] / LEVEL[1] ** 2
    cov = np.linalg.inv(info)
    return ModuleEstimate(cov @ vector, cov, prior_mean)


def _joint(As, ys):
    """All modules in one least squares: the stand once, one prior (centre 0) and one level reading."""
    n, p = len(As), 3 + N_OWN * len(As)
    info, vector = np.zeros((p, p)), np.zeros(p)
    for i, (A, y) in enumerate(zip(As, ys)):
        cols = np.r_[STAND, 3 + N_OWN * i + np.arange(N_OWN)]
        info[np.ix_(cols, cols)] += A.T @ A
        vector[cols] += A.T @ y
    info += np.diag(np.r_[PRIOR_SIGMA[:3], np.tile(PRIOR_SIGMA[3:], n)] ** -2.0)
    h = np.r_[LEVEL_ROW, np.zeros(p - 3)]
    info += np.outer(h, h) / LEVEL[1] ** 2
    vector += h * LEVEL[0] / LEVEL[1] ** 2
    cov = np.linalg.inv(info)
    return cov @ vector, cov


def test_fused_stand_and_modules_equal_the_joint_solution():
    rng = np.random.default_rng(3)
    As = [rng.normal(size=(40, 3 + N_OWN)) for _ in range(3)]
    ys = [rng.normal(size=40) for _ in As]
    # The refinement pass's prior is centred at its live estimate, not at zero.
    modules = [_module_posterior(A, y, np.r_[rng.normal(size=3), np.zeros(N_OWN)]) for A, y in zip(As, ys)]
    joint = fuse(modules, StandKnowledge(PRIOR_SIGMA[:3], LEVEL))
    mean, cov = _joint(As, ys)
    assert np.allclose(joint.stand, mean[:3], atol=1e-12)
    assert np.allclose(joint.stand_covariance, cov[:3, :3], atol=1e-12)
    for i, m in enumerate(joint.modules):
        own = 3 + N_OWN * i + np.arange(N_OWN)
        assert np.allclose(m.estimate[3:], mean[own], atol=1e-12)
        assert np.allclose(m.covariance[3:, 3:], cov[np.ix_(own, own)], atol=1e-12)
        assert np.allclose(m.covariance[:3, 3:], cov[:3, own], atol=1e-12)
        assert np.allclose(m.estimate[STAND], joint.stand)


def test_one_module_is_left_as_it_was():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(30, 3 + N_OWN))
    module = _module_posterior(A, rng.normal(size=30), np.zeros(3 + N_OWN))
    joint = fuse([module], StandKnowledge(PRIOR_SIGMA[:3], LEVEL))
    assert np.allclose(joint.modules[0].estimate, module.estimate, atol=1e-12)
    assert np.allclose(joint.modules[0].covariance, module.covariance, atol=1e-12)
