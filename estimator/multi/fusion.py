"""The shared stand errors fused from every module's own filter, by information.

Module i's filter estimates (s, theta_i): s the stand's errors (dpsi, dtheta_c, dlambda2),
theta_i the module's own. Its data y_i depend on s and theta_i only, and its prior is
independent between the two, so its marginal posterior on s is

    p_i(s) ∝ prior_i(s) level(s) L_i(s),     L_i(s) = ∫ p(y_i | s, theta_i) prior(theta_i) dtheta_i

and the joint posterior of the session is p(s | y_1..y_N) ∝ prior(s) level(s) prod_i L_i(s):
each module's marginal information on s, less its own prior and the level reading (which
every module's filter took in, but which is one measurement of the stand), plus them once.
Each module's parameters then follow from the fused s through the module's own
cross-covariance: p(theta_i | all) = ∫ p(theta_i | s, y_i) p(s | all) ds. For a
linear-Gaussian model both steps are exact, so this is the one joint filter's answer
(tests/estimator/multi/test_fusion.py checks it against the joint least squares).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..dynamic.layout import I_DLAMBDA2, I_DPSI, I_DTHETA

STAND = np.array([I_DPSI, I_DTHETA, I_DLAMBDA2])  # the shared block in a module's parameter vector
LEVEL_ROW = np.array([1.0, 0.0, -1.0])           # z = dpsi - dlambda2


@dataclass(frozen=True)
class ModuleEstimate:
    """One module's Gaussian estimate of its parameter vector (any consistent units)."""

    estimate: np.ndarray     # (p,)
    covariance: np.ndarray   # (p, p)
    prior_mean: np.ndarray   # (p,) the centre of the prior its filter started from


@dataclass(frozen=True)
class StandKnowledge:
    """What every module's filter knew of the stand besides its own data."""

    prior_sigma: np.ndarray          # (3,) the prior 1-sigma of s
    level: tuple[float, float] | None = None   # the level reading z = dpsi - dlambda2 and its sigma

    def level_information(self) -> tuple[np.ndarray, np.ndarray]:
        if self.level is None:
            return np.zeros((3, 3)), np.zeros(3)
        z, sigma = self.level
        return np.outer(LEVEL_ROW, LEVEL_ROW) / sigma**2, LEVEL_ROW * z / sigma**2


@dataclass(frozen=True)
class JointEstimate:
    stand: np.ndarray              # (3,)
    stand_covariance: np.ndarray   # (3, 3)
    modules: tuple[ModuleEstimate, ...]   # each conditioned on the fused stand; its stand block is the fused one


def fuse(modules: Sequence[ModuleEstimate], knowledge: StandKnowledge,
         prior_mean: np.ndarray | None = None) -> JointEstimate:
    """The session's estimate; `prior_mean` (3,) is the stand's prior centre counted once (default 0)."""
    if not modules:
        raise ValueError("no module to fuse")
    prior_info = np.diag(1.0 / np.square(knowledge.prior_sigma))
    level_info, level_vector = knowledge.level_information()
    centre = np.zeros(3) if prior_mean is None else np.asarray(prior_mean, float)
    information = prior_info + level_info
    vector = prior_info @ centre + level_vector
    marginal_inverses = []
    for m in modules:
        marginal_inverse = np.linalg.inv(m.covariance[np.ix_(STAND, STAND)])
        marginal_inverses.append(marginal_inverse)
        information += marginal_inverse - prior_info - level_info
        vector += marginal_inverse @ m.estimate[STAND] - prior_info @ m.prior_mean[STAND] - level_vector
    covariance = _symmetric(np.linalg.inv(information))
    stand = covariance @ vector
    fused = tuple(_condition(m, s_inverse, stand, covariance) for m, s_inverse in zip(modules, marginal_inverses))
    return JointEstimate(stand, covariance, fused)


def _condition(m: ModuleEstimate, marginal_inverse: np.ndarray, stand: np.ndarray,
               stand_covariance: np.ndarray) -> ModuleEstimate:
    """The module's parameters given the fused stand: x + G (s - x_s), P - G P_s. + G C G^T, G = P_.s P_ss^-1."""
    gain = m.covariance[:, STAND] @ marginal_inverse      # the stand rows of gain are the identity
    estimate = m.estimate + gain @ (stand - m.estimate[STAND])
    covariance = m.covariance - gain @ m.covariance[STAND, :] + gain @ stand_covariance @ gain.T
    return ModuleEstimate(estimate, _symmetric(covariance), m.prior_mean)


def _symmetric(a: np.ndarray) -> np.ndarray:
    symmetric: np.ndarray = 0.5 * (a + a.T)
    return symmetric
