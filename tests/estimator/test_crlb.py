"""The Cramér–Rao bound against METHOD.md section 7, a Monte-Carlo and the scaling laws."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.crlb import (
    bound_from_fisher,
    cramer_rao,
    fisher_information,
    maximum_likelihood,
    output_jacobian,
    parameter_names,
    parameters_of,
)
from triadcal.estimator.model import ARCMIN, StandErrors, sensor_output, specific_force
from triadcal.estimator.plan_optimise import bound_along_run
from triadcal.estimator.simulate import VirtualRig, preset, simulate, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan

# METHOD.md section 7: 1 kHz, 15 mg, 10 s still + 90 s, level reading 0.5', 1 sigma,
# in the deviation units (mg, %, arcmin, mm).
SECTION7 = {"W0_x": 0.089, "W0_y": 0.085, "W0_z": 0.059, "K_x": 0.0075, "K_y": 0.0096, "K_z": 0.0139,
            "alpha_x": 0.23, "alpha_y": 0.33, "beta_x": 0.26, "beta_z": 0.60, "gamma_y": 0.63, "gamma_z": 0.73,
            "delta_psi": 0.22, "delta_theta_c": 0.23, "delta_lambda2": 0.55,
            "dR_x": 0.85, "dR_y": 0.51, "dR_z": 0.52}


@pytest.mark.parametrize("name", ["table4-exp1", "table4-exp2"])
def test_bound_reproduces_method_section7(name):
    # Tolerance 6 %: the figures are printed to two digits (up to 2.3 % rounding at 0.22),
    # and METHOD.md says the smooth start changes them by a few per cent; our 15 s
    # quintic (half of T1) matches best, within 4.5 % everywhere (docs/planning.md).
    bound = cramer_rao(preset(name, None), level_sigma_arcmin=0.5)
    assert bound.unobservable == []
    assert bound.samples == 100_000
    for parameter, figure in SECTION7.items():
        assert bound.deviation_sigma(parameter) == pytest.approx(figure, rel=0.06), parameter


def test_analytic_jacobian_matches_finite_differences_of_the_simulator():
    config = preset("table4-exp2", None)
    triad = replace(config.truth.triad, nonlinearity=np.arange(9).reshape(3, 3) * 1e-3)
    config = with_overrides(replace(config, truth=replace(config.truth, triad=triad)), noise_mg=0.0,
                            truth=replace(config.truth, triad=triad, stand=StandErrors(0.01, -0.02, 0.005, 0.015)))
    t = np.linspace(0.0, 100.0, 801)
    G = output_jacobian(config, t, include_nonlinearity=True, include_timing=False)
    names = parameter_names(include_nonlinearity=True, include_timing=False)   # the timing: test below

    def outputs(cfg):
        return VirtualRig(cfg, np.random.default_rng(0)).outputs(t)

    for k, name in enumerate(names):
        h = 1e-6
        plus, minus = (outputs(_perturbed(config, name, s * h)) for s in (1, -1))
        numeric = (plus - minus) / (2 * h)
        assert np.abs(G[:, :, k] - numeric).max() <= 1e-5 * np.abs(numeric).max(), name


def _perturbed(config, name, h):
    truth, triad, stand = config.truth, config.truth.triad, config.truth.stand
    axis = "xyz".find(name[-1])
    if name in ("K_x", "K_y", "K_z"):
        triad = replace(triad, K=triad.K + h * np.eye(3)[axis])
    elif name.startswith("W0_"):
        triad = replace(triad, W0=triad.W0 + h * np.eye(3)[axis])
    elif name.startswith("dR_"):
        return replace(config, truth=replace(truth, delta_R_m=truth.delta_R_m + h * np.eye(3)[axis]))
    elif name.startswith("delta_"):
        key = {"delta_psi": "dpsi", "delta_theta_c": "dlambda1", "delta_lambda2": "dlambda2"}[name]
        stand = replace(stand, **{key: getattr(stand, key) + h})
    elif name.startswith("K_"):
        n = triad.nonlinearity.copy()
        n["xyz".index(name[2]), "xyz".index(name[3])] += h
        triad = replace(triad, nonlinearity=n)
    else:
        triad = replace(triad, **{name: getattr(triad, name) + h})
    return replace(config, truth=replace(truth, triad=triad, stand=stand))


def test_bound_matches_a_monte_carlo_of_the_linear_static_case():
    # With the stand known the model is linear per axis: W_i = K_i f_i + K_i m_ij f_j + K_i m_ik f_k + W0_i.
    # Ordinary least squares is then efficient, and its spread over noise draws must equal the bound
    # of the sensor parameters with the stand's held fixed (the Fisher submatrix).
    config = replace(preset("table4-exp1", None), trajectory=StaticPlan.standard(6, dwell_s=2.0, move_s=1.0),
                     sample_rate_hz=100.0)
    names = parameter_names()
    sensor = [i for i, n in enumerate(names) if not n.startswith(("delta_", "dR_"))]
    J = fisher_information(config, level_sigma_arcmin=None)[np.ix_(sensor, sensor)]
    bound = dict(zip([names[i] for i in sensor], np.sqrt(np.diag(np.linalg.inv(J)))))

    rig = VirtualRig(config, np.random.default_rng(7))
    t = config.sample_times()
    motion = config.trajectory.evaluate(t)
    s = config.truth.stand
    f = specific_force(motion.angle[:, 0] + s.dlambda1, motion.angle[:, 1] + s.dlambda2, motion.rate[:, 0],
                       motion.rate[:, 1], motion.acc[:, 0], motion.acc[:, 1], config.lever_arm_m, s.dpsi,
                       s.dtheta, config.g)
    design = np.column_stack([f, np.ones(len(t))])
    estimates = []
    for _ in range(400):
        W = rig.outputs(t)
        coef = np.linalg.lstsq(design, W, rcond=None)[0]  # (4, 3): column i is axis i
        K = np.diag(coef[:3])
        estimates.append([*K, *coef[3], coef[0, 1] / K[1], -coef[1, 0] / K[0], -coef[0, 2] / K[2],
                          coef[2, 0] / K[0], coef[1, 2] / K[2], -coef[2, 1] / K[1]])
    spread = np.std(np.array(estimates), axis=0)
    order = ["K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z", "alpha_x", "alpha_y", "beta_x", "beta_z",
             "gamma_y", "gamma_z"]
    for name, value in zip(order, spread):
        # 400 draws estimate a standard deviation to 3.5 % (1 sigma); 12 % is over 3 sigma.
        assert value == pytest.approx(bound[name], rel=0.12), name


def test_bound_is_proportional_to_the_noise():
    base = preset("table4-exp1", None)
    a = cramer_rao(with_overrides(base, noise_mg=15.0), level_sigma_arcmin=0.5)
    b = cramer_rao(with_overrides(base, noise_mg=5.0), level_sigma_arcmin=0.5 / 3)
    for name in a.names:
        assert b.sigma[name] == pytest.approx(a.sigma[name] / 3, rel=1e-6), name


def test_bound_shrinks_as_one_over_root_duration_for_long_runs():
    base = with_overrides(preset("table4-exp1", None), sample_rate_hz=50.0)
    short = cramer_rao(replace(base, trajectory=HarmonicLaw(still_s=0.0, oscillation_s=240.0)), level_sigma_arcmin=0.5)
    long = cramer_rao(replace(base, trajectory=HarmonicLaw(still_s=0.0, oscillation_s=960.0)), level_sigma_arcmin=0.25)
    for name in without_timing(short.names):  # the smooth start makes the scaling approximate (3 % here)
        assert long.sigma[name] / short.sigma[name] == pytest.approx(0.5, rel=0.04), name
    # The offset like the others (4.2 % here); the drift is the slope of a lag ramp: T^-3/2.
    assert long.sigma["offset_ms"] / short.sigma["offset_ms"] == pytest.approx(0.5, rel=0.05)
    assert long.sigma["drift_ppm"] / short.sigma["drift_ppm"] == pytest.approx(0.125, rel=0.05)


def without_timing(names):
    return [n for n in names if n not in ("offset_ms", "drift_ppm")]


def test_without_the_level_reading_dlambda2_and_gamma_y_gamma_z_are_not_observable():
    config = preset("table4-exp1", None)
    without = cramer_rao(config, level_sigma_arcmin=None)
    assert sorted(without.unobservable) == ["delta_lambda2", "gamma_y", "gamma_z"]
    assert all(without.sigma[n] is None for n in without.unobservable)
    assert all(without.sigma[n] > 0 for n in without.names if n not in without.unobservable)
    # the same when the configuration says the run has no level check
    assert cramer_rao(replace(config, with_level_check=False)).unobservable == without.unobservable
    assert cramer_rao(config).unobservable == []


def test_one_still_position_observes_no_single_parameter():
    # Three constant outputs fix three combinations (e.g. K_x + W0_x), no parameter on its own.
    still = replace(preset("table4-exp1", None), trajectory=HarmonicLaw(still_s=10.0, oscillation_s=0.0),
                    sample_rate_hz=100.0)
    bound = cramer_rao(still)
    assert bound.unobservable == list(bound.names)
    assert all(v is None for v in bound.sigma.values())


def test_decimated_fisher_sum_agrees_with_the_full_rate_sum():
    config = preset("table4-exp2", None)
    full = cramer_rao(config)
    along = bound_along_run(config, evaluation_rate_hz=100.0).bound(-1)
    for name in full.names:
        assert along.sigma[name] == pytest.approx(full.sigma[name], rel=5e-3), name


def test_level_reading_enters_as_one_row():
    config = preset("table4-exp1", None)
    J0 = fisher_information(config, level_sigma_arcmin=None)
    J1 = fisher_information(config, level_sigma_arcmin=0.5)
    names = parameter_names()
    h = np.zeros(len(names))
    h[names.index("delta_psi")], h[names.index("delta_lambda2")] = 1.0, -1.0
    np.testing.assert_allclose(J1 - J0, np.outer(h, h) / (0.5 * ARCMIN) ** 2, rtol=1e-9, atol=1e-6)


def test_the_maximum_likelihood_estimate_reaches_the_bound_on_dynamic_runs():
    # Monte-Carlo of the full nonlinear case: simulated runs, the efficient estimator, errors / bound.
    config = replace(with_overrides(preset("table4-exp1", None), sample_rate_hz=100.0),
                     trajectory=HarmonicLaw(oscillation_s=40.0))
    bound = cramer_rao(config, include_timing=False)   # the estimator knows the motion, so the timing
    sigma_si, _ = bound_from_fisher(bound.fisher, bound.names)
    sigma = np.array([sigma_si[n] for n in bound.names])
    truth = parameters_of(config)
    normalised = []
    for seed in range(40):
        sim = simulate(config, np.random.default_rng(seed))
        level = sim.run.meta.level_check.delta_psi_minus_delta_lambda2_arcmin
        normalised.append((maximum_likelihood(config, sim.run.outputs, level) - truth) / sigma)
    rms = np.sqrt(np.mean(np.square(normalised), axis=0))
    # 40 draws estimate an RMS to 11 % (1 sigma): 0.6..1.45 per parameter, 0.88..1.12 pooled
    assert np.all((rms > 0.6) & (rms < 1.45)), dict(zip(bound.names, rms.round(2)))
    assert 0.88 < np.sqrt(np.mean(np.square(normalised))) < 1.12


def test_the_two_clocks_bounds_and_their_cost_to_the_others():
    """METHOD.md section 9: offset 0.13 ms and drift 2.1 ppm on table4-exp1; the others move under 1 %."""
    config = preset("table4-exp1", None)
    with_timing, without = cramer_rao(config), cramer_rao(config, include_timing=False)
    assert with_timing.sigma["offset_ms"] == pytest.approx(0.13, rel=0.1)
    assert with_timing.sigma["drift_ppm"] == pytest.approx(2.1, rel=0.1)
    for name in without.names:
        assert 1.0 <= with_timing.sigma[name] / without.sigma[name] < 1.01, name
    # dW/d offset is the outputs' rate along the motion: a lag of 1 us moves them by 1 us of motion.
    t = np.linspace(20.0, 21.0, 11)
    G = output_jacobian(config, t)
    rig = VirtualRig(config, None)
    moved = sensor_output(rig.specific_force(t + 1e-6), config.truth.triad) - \
        sensor_output(rig.specific_force(t), config.truth.triad)
    np.testing.assert_allclose(G[:, :, -2] * 1e-6, moved, rtol=1e-3, atol=1e-9)
