"""The optional K_ij block (nonlinearity / cross-coupling, METHOD.md section 3) of the dynamic filter."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.crlb import bound_in_report_units, cramer_rao
from triadcal.estimator.dynamic import DynamicCalibrator, DynamicOptions, calibrate_dynamic
from triadcal.estimator.dynamic.blocks import Projection, b2_velocity, base_rotation, step_sums, velocity_increment
from triadcal.estimator.dynamic.errormodel import b1_jacobian, b2_linearised
from triadcal.estimator.dynamic.layout import PRIOR_SIGMA_TIMING, SL_KIJ, TIMING_NAMES
from triadcal.estimator.model import NONLINEARITY_NAMES
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunMeta, write_run
from triadcal.estimator.simulate import preset, simulate

# A few 1e-3 /g, both signs, on and off the diagonal.
TRUE_KIJ = np.array([[2.0, -1.0, 1.5], [1.0, -2.0, 0.5], [-1.5, 1.0, 2.5]]) * 1e-3


@pytest.fixture(scope="module")
def nonlinear_run():
    """A short table4-exp1 run (200 Hz, 20 s of oscillation) whose triad has TRUE_KIJ."""
    rng = np.random.default_rng(0)
    config = preset("table4-exp1", rng)
    triad = replace(config.truth.triad, nonlinearity=TRUE_KIJ)
    config = replace(config, sample_rate_hz=200.0, trajectory=replace(config.trajectory, oscillation_s=20.0),
                     truth=replace(config.truth, triad=triad))
    sim = simulate(config, rng)
    return sim, cramer_rao(config, include_nonlinearity=True)


@pytest.fixture(scope="module")
def results(nonlinear_run):
    sim, _ = nonlinear_run
    return {on: calibrate_dynamic(sim.run, DynamicOptions(nonlinearity=on)) for on in (True, False)}


def _z(result, truth):
    values, sigma, true = result.flat(), result.flat_sigma(), truth.flat()
    return {k: (values[k] - true[k]) / sigma[k] for k in values if values[k] is not None}


def test_k_ij_columns_match_finite_differences():
    rng = np.random.default_rng(3)
    nominal = RunMeta().nominal()
    p = rng.normal(0, 0.01, SL_KIJ.stop)             # K_ij of 1e-2 /g: their coupling into the others shows
    t = np.arange(12) * 1e-3
    sums = step_sums(t, rng.normal(0, 1, (12, 2)), rng.normal(0, 200, (12, 3)), np.array([11]), quadratic=True)

    def central_difference(f, h=1e-6):
        return np.stack([(f(p + h * e) - f(p - h * e)) / (2 * h) for e in np.eye(len(p))], axis=1)

    def b1(q):
        return velocity_increment(sums.S0[0], sums.T[0], sums.duration[0], Projection.at(q, nominal), nominal.g_mps2,
                                  sums.X[0])

    phi = b1_jacobian(sums.S0[0], sums.T[0], Projection.at(p, nominal), nominal, sums.X[0])
    assert phi.shape == (3, 27)
    assert np.abs(phi[:, SL_KIJ]).min(axis=0).max() > 1e-3 * np.abs(phi).max()   # the K_ij columns are not empty
    assert np.allclose(phi, central_difference(b1), atol=1e-9 * np.abs(phi).max())
    # The nonlinear term couples into the other sensor columns: the 18-parameter Jacobian differs.
    phi_linear = b1_jacobian(sums.S0[0], sums.T[0], Projection.at(p[:18], nominal), nominal)
    assert np.abs(phi[:, :18] - phi_linear).max() > 1e-3 * np.abs(phi_linear).max()

    c0, w = base_rotation(rng.normal(0, 1, (1, 2)))[0], rng.normal(0, 1, 3)
    _, h2 = b2_linearised(c0, w, Projection.at(p, nominal))
    assert np.allclose(h2, central_difference(lambda q: b2_velocity(c0, w, Projection.at(q, nominal))),
                       atol=1e-9 * np.abs(h2).max())
    assert not h2[:, SL_KIJ].any()                   # B2 sees only the motion


def test_block_recovers_k_ij_at_the_cramer_rao_bound(nonlinear_run, results):
    sim, bound = nonlinear_run
    result = results[True]
    assert result.values.nonlinearity_per_g is not None
    z = _z(result, sim.truth)
    assert len(z) == 29 and all(name in z for name in NONLINEARITY_NAMES + TIMING_NAMES)   # 27 and the two clocks
    assert max(abs(v) for v in z.values()) < 3.5, z
    # On this short run the data alone leave the drift at 120 ppm, wider than the filter's prior
    # (100 ppm), so the bound to meet is the one with that prior's information added.
    fisher = bound.fisher.copy()
    timing = [bound.names.index(n) for n in TIMING_NAMES]
    fisher[timing, timing] += PRIOR_SIGMA_TIMING ** -2.0
    with_prior = bound_in_report_units(fisher, bound.names, bound.K_nominal, bound.duration_s, bound.samples)
    ratio = {k: result.flat_sigma()[k] / with_prior.sigma[k] for k in z}
    # Every parameter, K_ij and the clocks included (bound ~1e-3 /g on this short run, ~2e-4 on the full preset).
    assert all(0.7 < r < 1.3 for r in ratio.values()), ratio


def test_without_the_block_the_other_parameters_are_biased(nonlinear_run, results):
    sim, _ = nonlinear_run
    on, off = _z(results[True], sim.truth), _z(results[False], sim.truth)
    assert results[False].values.nonlinearity_per_g is None and "K_xx" not in off
    worst = max(off, key=lambda k: abs(off[k]))
    assert abs(off[worst]) > 5, off                   # W0_x here: f_x^2 K_xx looks like a bias
    assert abs(on[worst]) < 3.5


def test_calibrate_command_estimates_k_ij_with_the_flag(nonlinear_run, tmp_path, capsys):
    sim, _ = nonlinear_run
    write_run(tmp_path / "run.csv", sim.run)
    out = tmp_path / "result.json"
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "dynamic", "--nonlinearity",
                 "-o", str(out)]) == 0
    assert "K_xy" in capsys.readouterr().out
    result = CalibrationResult.load(out)
    values, sigma, true = result.flat(), result.flat_sigma(), sim.truth.flat()
    for name in NONLINEARITY_NAMES:
        assert abs(values[name] - true[name]) < 3.5 * sigma[name], name


def test_nonlinearity_flag_only_with_the_dynamic_method(nonlinear_run, tmp_path, capsys):
    sim, _ = nonlinear_run
    write_run(tmp_path / "run.csv", sim.run)
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "static", "--nonlinearity"]) == 2
    assert "--nonlinearity applies to the dynamic method only" in capsys.readouterr().err


def test_chunks_give_the_same_history_with_the_block(nonlinear_run):
    """The quadratic data sums are per chunk like the others: a stream and a file agree."""
    run = nonlinear_run[0].run
    histories = []
    for chunk in (run.samples, 137):
        cal = DynamicCalibrator(run.meta, DynamicOptions(nonlinearity=True, refine=False))
        for start in range(0, run.samples, chunk):
            cal.update(run.t[start:start + chunk], run.angles_rad[start:start + chunk],
                       run.outputs[start:start + chunk])
        histories.append(cal.track)
    whole, streamed = histories
    assert whole.names[-11:] == NONLINEARITY_NAMES + TIMING_NAMES and whole.values.shape[1] == 29
    assert np.array_equal(streamed.t, whole.t)
    assert np.allclose(streamed.values, whole.values, rtol=1e-10, atol=1e-9)
    assert np.allclose(streamed.sigma, whole.sigma, rtol=1e-9, atol=1e-12)
