"""B1, B2 and the error equations against physics and finite differences."""
import numpy as np

from triadcal.estimator.dynamic import DynamicOptions
from triadcal.estimator.dynamic.blocks import (
    Projection,
    b2_velocity,
    base_rotation,
    platter_rate_of_readings,
    reading_rates,
    step_sums,
    velocity_increment,
)
from triadcal.estimator.dynamic.errormodel import b1_jacobian, b1_linearised, b2_linearised
from triadcal.estimator.dynamic.layout import N_PARAMS, PARAMETERS, report_offset, report_scale
from triadcal.estimator.model import ARCMIN
from triadcal.estimator.runfile import RunMeta


def _truth_vector(sim, nominal):
    true = sim.truth.flat()
    return (np.array([true[n] for n in PARAMETERS]) - report_offset(nominal)) / report_scale(nominal)


def _central_difference(f, p, h=1e-6):
    return np.stack([(f(p + h * e) - f(p - h * e)) / (2 * h) for e in np.eye(N_PARAMS)], axis=1)


def test_jacobians_match_finite_differences():
    rng = np.random.default_rng(3)
    nominal = RunMeta().nominal()
    p = rng.normal(0, 0.01, N_PARAMS)
    t = np.arange(12) * 1e-3
    sums = step_sums(t, rng.normal(0, 1, (12, 2)), rng.normal(0, 200, (12, 3)), np.array([11]))

    def b1(q):
        return velocity_increment(sums.S0[0], sums.T[0], sums.duration[0], Projection.at(q, nominal), nominal.g_mps2)

    phi = b1_jacobian(sums.S0[0], sums.T[0], Projection.at(p, nominal), nominal)
    assert np.allclose(phi, _central_difference(b1, p), atol=1e-9 * np.abs(phi).max())

    c0, w = base_rotation(rng.normal(0, 1, (1, 2)))[0], rng.normal(0, 1, 3)
    _, h2 = b2_linearised(c0, w, Projection.at(p, nominal))
    numeric = _central_difference(lambda q: b2_velocity(c0, w, Projection.at(q, nominal)), p)
    assert np.allclose(h2, numeric, atol=1e-9 * np.abs(h2).max())


def test_b1_and_b2_agree_at_the_truth_on_a_noise_free_run(simulated_run):
    """Integrating the re-projected outputs gives the velocity of O that the readings and R give."""
    sim = simulated_run(noise_mg=0.0, sample_rate_hz=500.0, oscillation_s=30.0)
    run, nominal = sim.run, sim.run.meta.nominal()
    x = Projection.at(_truth_vector(sim, nominal), nominal)
    ends = np.arange(50, run.samples - 50, 5)
    sums = step_sums(run.t[ends[0]:], run.angles_rad[ends[0]:], run.outputs[ends[0]:] - nominal.W0,
                     ends[1:] - ends[0])
    increments = np.array([velocity_increment(sums.S0[j], sums.T[j], sums.duration[j], x, nominal.g_mps2)
                           for j in range(len(ends) - 1)])
    now, rate = reading_rates(run.t, run.angles_rad, run.t[ends], DynamicOptions().rate_half_window_s)
    c0, w = base_rotation(now), platter_rate_of_readings(now, rate)
    v2 = np.array([b2_velocity(c0[k], w[k], x) for k in range(len(ends))])
    v1 = v2[0] + np.concatenate([np.zeros((1, 3)), np.cumsum(increments, axis=0)])
    assert np.abs(v2).max() > 0.2                      # the point O really moves (m/s)
    # What is left is the truncation of the rate's central difference, l''' h^2 / 6 |R| ~ 1e-5 m/s,
    # a few per cent of one 10 ms step's noise (~5e-4 m/s at 15 mg).
    assert np.abs(v1 - v2).max() < 3e-5
    # A wrong lever arm breaks the agreement: B2 sees the motion of another point.
    p_wrong = _truth_vector(sim, nominal)
    p_wrong[PARAMETERS.index("dR_x")] += 1e-3
    v2_wrong = np.array([b2_velocity(c0[k], w[k], Projection.at(p_wrong, nominal)) for k in range(len(ends))])
    assert np.abs(v1 - v2_wrong).max() > 1e-4
    # So does a wrong levelling error: gravity leaks into the horizontal velocity.
    p_tilt = _truth_vector(sim, nominal)
    p_tilt[PARAMETERS.index("delta_psi")] += 1 * ARCMIN
    x_tilt = Projection.at(p_tilt, nominal)
    drift = sum(velocity_increment(sums.S0[j], sums.T[j], sums.duration[j], x_tilt, nominal.g_mps2)
                for j in range(len(ends) - 1))
    assert np.linalg.norm(drift - (v1[-1] - v1[0])) > 1e-2


def test_a_stack_of_steps_gives_each_steps_own_terms():
    """The refinement pass computes a batch at once: stacked sums must give what each step alone
    gives (with the K_ij block too), as the closed loop computes them one by one."""
    rng = np.random.default_rng(5)
    nominal = RunMeta().nominal()
    ends = np.array([7, 15, 22, 31, 40])
    t = np.arange(41) * 1e-3
    for quadratic, n in ((False, N_PARAMS), (True, N_PARAMS + 9)):
        sums = step_sums(t, rng.normal(0, 1, (41, 2)), rng.normal(0, 200, (41, 3)), ends, quadratic=quadratic)
        x = Projection.at(rng.normal(0, 0.01, n), nominal)
        steps = np.arange(len(ends) - 1)
        dv, phi = b1_linearised(sums, steps, x, nominal)
        for j in steps:
            dv_j, phi_j = b1_linearised(sums, int(j), x, nominal)
            assert np.allclose(dv[j], dv_j, rtol=1e-12, atol=0) and np.allclose(phi[j], phi_j, rtol=1e-12, atol=0)
        c0, w = base_rotation(rng.normal(0, 1, (4, 2))), rng.normal(0, 1, (4, 3))
        v, h2 = b2_linearised(c0, w, x)
        for k in range(4):
            v_k, h2_k = b2_linearised(c0[k], w[k], x)
            assert np.allclose(v[k], v_k, rtol=1e-12, atol=0) and np.allclose(h2[k], h2_k, rtol=1e-12, atol=0)
