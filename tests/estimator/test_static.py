"""The standard (static) method against the simulator's truth and against first-order physics."""
import json
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dwell import CalibrationInputError, find_dwells
from triadcal.estimator.model import ARCMIN, MISALIGNMENT_NAMES, StandErrors
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData
from triadcal.estimator.simulate import preset, simulate, triad_from_deviations, with_overrides
from triadcal.estimator.static import calibrate_static, static_so_far
from triadcal.estimator.trajectory import StaticPlan
from triadcal.estimator.uncertainty import StandAccuracy

# The virtual stand is level and its angle readings exact: its spec sheet may say so.
PERFECT_STAND = StandAccuracy(0.0, 0.0, stated=True)


def static_run(seed=0, positions=12, stand=StandErrors(), **overrides):
    rng = np.random.default_rng(seed)
    config = preset("static-12", rng)
    config = with_overrides(config, truth=replace(config.truth, stand=stand),
                            trajectory=StaticPlan.standard(positions, dwell_s=60.0), **overrides)
    return simulate(config, rng)


def type_a(result):
    """The method's own sigma: the type A part of its uncertainty."""
    return {n: p.type_a for n, p in result.uncertainty_budget.parameters.items()}


def test_normalised_errors_over_20_seeds_are_honest():
    """Level stand that states so (type B nil), 12 positions, 60 s dwell, 100 Hz, 15 mg:
    (estimate - truth)/sigma ~ N(0, 1)."""
    errors = {}
    for seed in range(20):
        sim = static_run(seed, stand_accuracy=PERFECT_STAND)
        result = calibrate_static(sim.run)
        values, sigmas, truth = result.flat(), result.flat_sigma(), sim.truth.flat()
        for name, value in values.items():
            if value is not None:
                errors.setdefault(name, []).append((value - truth[name]) / sigmas[name])
    assert {"K_x", "W0_z", "alpha_x", "gamma_z", "K_xx", "K_zy"} <= set(errors)
    pooled = np.sqrt(np.mean(np.concatenate(list(errors.values())) ** 2))
    assert 0.8 <= pooled <= 1.25
    per_parameter = {name: np.sqrt(np.mean(np.square(e))) for name, e in errors.items()}
    assert all(0.5 <= rms <= 1.6 for rms in per_parameter.values()), per_parameter


def test_noise_free_run_recovers_the_model_exactly_with_nonlinearity():
    triad = triad_from_deviations((10.0, 6.8, -6.0), (0.5, 1.0, -1.5),
                                  {"alpha_x": -18, "alpha_y": 30, "beta_x": -24, "beta_z": -12,
                                   "gamma_y": 18, "gamma_z": -30})
    nl = np.array([[2e-3, -1e-3, 5e-4], [3e-4, -2e-3, 1e-3], [-5e-4, 7e-4, 1.5e-3]])
    sim = static_run(1, noise_mg=0.0)
    config = replace(sim.config, truth=replace(sim.config.truth, triad=replace(triad, nonlinearity=nl)))
    sim = simulate(config, np.random.default_rng(1))
    result = calibrate_static(sim.run)
    for name, value in result.flat().items():
        truth = sim.truth.flat()[name]
        if value is not None:
            assert value == pytest.approx(truth, abs=1e-7 * max(1.0, abs(truth))), name


def test_result_round_trips_through_its_json_with_nulls_and_nominal():
    result = calibrate_static(static_run(7, positions=6).run)
    back = CalibrationResult.from_json(json.loads(json.dumps(result.to_json())))
    assert back.flat() == result.flat() and back.flat_sigma() == result.flat_sigma()
    assert back.values.nonlinearity_per_g[0][1] is None and back.values.stand is None
    assert back.nominal() == result.nominal() == Nominal((174.0,) * 3, (1500.0,) * 3)


def test_six_faces_do_not_excite_the_cross_terms():
    result = calibrate_static(static_run(2, positions=6).run)
    nl = result.values.nonlinearity_per_g
    assert all(nl[i][i] is not None for i in range(3))
    assert all(nl[i][j] is None for i in range(3) for j in range(3) if i != j)
    assert result.sigma.nonlinearity_per_g[0][1] is None
    assert result.values.stand is None and result.values.delta_R_mm is None


def first_order_force_error(readings, dpsi, dtheta):
    """d f (frame 2) of a stand tilted by dpsi about zeta and dtheta about eta, to first order.

    f = Rx(-l2) Ry(-l1 - dtheta) Rz(-dpsi) e_xi: Rz(-dpsi) e_xi = (1, -dpsi, 0) adds
    -dpsi * Rx(-l2) e_y, and dtheta turns the outer axis: d/dl1 of (cos l1, sin l1 sin l2, sin l1 cos l2).
    """
    l1, l2 = readings[:, 0], readings[:, 1]
    d_psi = -dpsi * np.column_stack([np.zeros_like(l2), np.cos(l2), -np.sin(l2)])
    d_theta = dtheta * np.column_stack([-np.sin(l1), np.cos(l1) * np.sin(l2), np.cos(l1) * np.cos(l2)])
    return d_psi + d_theta


def predicted_bias(sim, result, dpsi, dtheta):
    """The static LS projection of the first-order output error A df onto its own regressors."""
    dwells = find_dwells(sim.run)
    readings = np.array([sim.run.angles_rad[d.start:d.stop].mean(axis=0) for d in dwells])
    counts = np.array([d.samples for d in dwells], float)
    l1, l2 = readings[:, 0], readings[:, 1]
    f = np.column_stack([np.cos(l1), np.sin(l1) * np.sin(l2), np.sin(l1) * np.cos(l2)])
    triad = sim.config.truth.triad
    dW = first_order_force_error(readings, dpsi, dtheta) @ (triad.K[:, None] * triad.M).T
    nl = result.values.nonlinearity_per_g
    bias = {}
    for i, axis in enumerate("xyz"):
        used = [j for j in range(3) if nl[i][j] is not None]
        X = np.column_stack([f, np.ones(len(f))] + [f[:, i] * f[:, j] for j in used])
        shift = np.linalg.solve((X * counts[:, None]).T @ X, (X * counts[:, None]).T @ dW[:, i])
        K = triad.K[i]
        bias[f"K_{axis}"] = shift[i]
        bias[f"W0_{axis}"] = shift[3]
        for j in range(3):
            if j != i:  # m_ij = a_ij / K_i, to first order
                bias[(i, j)] = shift[j] / K - triad.M[i, j] * shift[i] / K
        for k, j in enumerate(used):
            bias[f"K_{axis}{'xyz'[j]}"] = shift[4 + k] / K
    sign_and_place = {"alpha_y": (-1, (0, 1)), "beta_z": (1, (0, 2)), "alpha_x": (1, (1, 0)),
                      "gamma_z": (-1, (1, 2)), "beta_x": (-1, (2, 0)), "gamma_y": (1, (2, 1))}
    for name, (sign, place) in sign_and_place.items():
        bias[name] = sign * bias.pop(place) / ARCMIN
    return bias


DPSI, DTHETA = 30 * ARCMIN, -20 * ARCMIN


def second_order(name):
    """What first order leaves out: (30')^2 ~ 8e-5, i.e. 0.3' in angles, 0.1 mg in W0, 2e-4 in K and K_ij."""
    if name in MISALIGNMENT_NAMES:
        return 0.3
    if name.startswith("W0_"):
        return 0.1e-3 * 174
    return 2e-4 * (174 if len(name) == 3 else 1)


def test_levelling_errors_bias_the_static_method_as_first_order_physics_predicts():
    """Seed eq. 6, the static method's weak spot, on the 12-position plan."""
    sim = static_run(3, stand=StandErrors(dpsi=DPSI, dtheta=DTHETA), noise_mg=0.5)
    result = calibrate_static(sim.run)
    predicted = predicted_bias(sim, result, DPSI, DTHETA)
    values, sigmas, truth = result.flat(), type_a(result), sim.truth.flat()
    for name, bias in predicted.items():
        error = values[name] - truth[name]
        assert error == pytest.approx(bias, abs=second_order(name) + 4 * sigmas[name]), name
    # the bias is the weak spot: far outside the method's own sigma
    assert abs(values["gamma_y"] - truth["gamma_y"]) > 20 * sigmas["gamma_y"]
    assert abs(values["W0_x"] - truth["W0_x"]) > 20 * sigmas["W0_x"]


def test_six_face_plan_bias_matches_the_closed_form():
    """On the six faces, to first order: d(beta_x) = -dtheta, d(gamma_y) = d(gamma_z) = +dpsi,
    dW0_x = -g dtheta (in output units K_x dtheta), dK_xx = +dtheta, dW0_y = -K_y dpsi / 2, dK_yy = +dpsi / 2.

    METHOD.md section 6 (the seed) writes d(gamma_y) = -dpsi - dlambda2; with METHOD.md's own C_H2 the
    +y face reads f_z = +dpsi, so gamma_y moves by +dpsi here (the seed's dpsi has the opposite sign).
    """
    sim = static_run(4, positions=6, stand=StandErrors(dpsi=DPSI, dtheta=DTHETA), noise_mg=0.2)
    # an orthogonal triad, so that no product of dpsi or dtheta with a misalignment enters
    square = replace(sim.config.truth.triad, **{n: 0.0 for n in MISALIGNMENT_NAMES})
    sim = simulate(replace(sim.config, truth=replace(sim.config.truth, triad=square)), np.random.default_rng(4))
    result = calibrate_static(sim.run)
    v, t = result.flat(), sim.truth.flat()
    K = sim.config.truth.triad.K
    assert v["beta_x"] - t["beta_x"] == pytest.approx(-DTHETA / ARCMIN, abs=0.5)
    assert v["gamma_y"] - t["gamma_y"] == pytest.approx(DPSI / ARCMIN, abs=0.5)
    assert v["gamma_z"] - t["gamma_z"] == pytest.approx(DPSI / ARCMIN, abs=0.5)
    assert v["W0_x"] - t["W0_x"] == pytest.approx(-K[0] * DTHETA, abs=0.02)
    assert v["W0_y"] - t["W0_y"] == pytest.approx(-K[1] * DPSI / 2, abs=0.02)
    assert v["W0_z"] - t["W0_z"] == pytest.approx(0.0, abs=0.02)
    assert v["K_xx"] - t["K_xx"] == pytest.approx(DTHETA, abs=2e-4)
    assert v["K_yy"] - t["K_yy"] == pytest.approx(DPSI / 2, abs=2e-4)
    for name in ("alpha_x", "alpha_y", "beta_z"):
        assert v[name] - t[name] == pytest.approx(0.0, abs=0.5), name


def test_free_hand_run_is_refused_with_a_reason():
    sim = static_run(5)
    free = RunData(sim.run.t, None, sim.run.outputs, sim.run.meta)
    with pytest.raises(CalibrationInputError, match="needs the stand's angle readings"):
        calibrate_static(free)


def test_too_few_positions_says_how_many():
    sim = static_run(6)
    short = sim.run.slice(0, int(4 * 66 * 100))
    with pytest.raises(CalibrationInputError, match=r"found 4 dwell position\(s\); the static method needs at least 6"):
        calibrate_static(short)


def first_positions(sim, plan, positions):
    """The run up to just after the end of its positions-th dwell, as the live method has it then."""
    run = sim.run
    end = plan.dwell_intervals()[positions - 1][1]
    n = int(np.searchsorted(run.t - run.t[0], end + 0.5))
    return RunData(run.t[:n], run.angles_rad[:n], run.outputs[:n], run.meta)


# The standard plan shows +x, -x, +y, -y, +z, -z: what each prefix of it determines.
DETERMINED_AFTER = {1: set(), 2: {"K_x", "W0_y", "W0_z"},
                    3: {"K_x", "W0_y", "W0_z"},  # +y alone cannot tell K_y from its second-order term
                    4: {"K_x", "K_y", "W0_x", "W0_y", "W0_z", "alpha_x", "alpha_y"},
                    5: {"K_x", "K_y", "W0_x", "W0_y", "W0_z", "alpha_x", "alpha_y", "beta_z", "gamma_z"}}


def test_before_the_sixth_position_what_is_determined_meets_the_truth_within_u():
    """6 seeds of static-12's triad on the 6-position plan, levelling and angle sensors stated
    (type B): (estimate - truth)/u of everything determined after 2 to 5 positions is N(0, 1)-like."""
    plan = StaticPlan.standard(6, dwell_s=8.0, move_s=4.0)
    errors = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        sim = simulate(with_overrides(preset("static-12", rng), trajectory=plan, sample_rate_hz=100.0), rng)
        truth = sim.truth.flat()
        for positions, names in DETERMINED_AFTER.items():
            so_far = static_so_far(first_positions(sim, plan, positions))
            assert so_far.positions == positions and set(so_far.values) == names, positions
            errors += [(value - truth[name]) / so_far.sigma[name] for name, value in so_far.values.items()]
    errors = np.array(errors)
    assert len(errors) == 6 * 22 and np.abs(errors).max() < 4.0
    assert 0.6 <= np.sqrt(np.mean(errors**2)) <= 1.4
    # At six positions it is the full method: the same values and u.
    full, so_far = calibrate_static(sim.run), static_so_far(sim.run)
    for name, value in so_far.values.items():
        assert value == pytest.approx(full.flat()[name], rel=1e-9), name
        assert so_far.sigma[name] == pytest.approx(full.flat_sigma()[name], rel=1e-6), name
