"""The scalar method against the simulator's truth (in the scalar frame) and against imu_tk on real data."""
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.dwell import CalibrationInputError, MovingVariance
from triadcal.estimator.model import ARCMIN
from triadcal.estimator.runfile import RunData, read_run
from triadcal.estimator.scalar import calibrate_scalar
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import StaticPlan, angles_for_up_direction
from triadcal.estimator.triad_frame import (
    axis_sensitivities,
    inter_axis_angles_arcmin,
    sensitivity_matrix,
    to_scalar_convention,
)

PEER = Path(__file__).resolve().parents[2] / ".." / "shared" / "peers" / "imu_tk"


def static_run(seed=0, **overrides):
    rng = np.random.default_rng(seed)
    return simulate(with_overrides(preset("static-12", rng), **overrides), rng)


def free_hand(run: RunData) -> RunData:
    return RunData(run.t, None, run.outputs, run.meta)


def test_scalar_convention_keeps_what_no_rotation_changes():
    truth = static_run(0).truth.values
    scalar = to_scalar_convention(truth)
    assert [scalar.misalignment_arcmin[n] for n in ("alpha_y", "beta_z", "gamma_z")] == [None] * 3
    A, L = sensitivity_matrix(truth), sensitivity_matrix(scalar)
    assert np.allclose(L, np.tril(L)) and (np.diag(L) > 0).all()
    # same Gram matrix A A^T: L differs from A by a rotation only
    assert np.allclose(L @ L.T, A @ A.T, rtol=1e-12)
    assert np.allclose(axis_sensitivities(scalar), axis_sensitivities(truth), rtol=1e-12)
    for pair, angle in inter_axis_angles_arcmin(truth).items():
        assert inter_axis_angles_arcmin(scalar)[pair] == pytest.approx(angle, abs=1e-9)
    # A result that leaves W0 null rotates all the same (it raised a TypeError).
    without_W0 = to_scalar_convention(replace(truth, W0_mV=(None, None, None)))
    assert without_W0.W0_mV == (None, None, None) and without_W0.K_mV_per_g == pytest.approx(scalar.K_mV_per_g)


def test_normalised_errors_over_20_seeds_are_honest():
    """Level stand, 12 positions, 60 s, 100 Hz, 15 mg; truth rotated into the scalar convention."""
    errors = {}
    for seed in range(20):
        sim = static_run(seed)
        result = calibrate_scalar(sim.run)
        truth = to_scalar_convention(sim.truth.values).flat()
        for name, value in result.flat().items():
            if value is not None:
                errors.setdefault(name, []).append((value - truth[name]) / result.flat_sigma()[name])
    assert set(errors) == {"K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z", "alpha_x", "beta_x", "gamma_y"}
    pooled = np.sqrt(np.mean(np.concatenate(list(errors.values())) ** 2))
    assert 0.8 <= pooled <= 1.25
    per_parameter = {name: np.sqrt(np.mean(np.square(e))) for name, e in errors.items()}
    assert all(0.5 <= rms <= 1.6 for rms in per_parameter.values()), per_parameter


def test_noise_free_fit_is_exact_and_insensitive_to_levelling():
    from triadcal.estimator.model import StandErrors
    sim = static_run(1, noise_mg=0.0)
    misleveled = StandErrors(dpsi=60 * ARCMIN, dtheta=-45 * ARCMIN)
    tilted = replace(sim.config, truth=replace(sim.config.truth, stand=misleveled))
    for run in (sim.run, simulate(tilted, np.random.default_rng(1)).run):
        result = calibrate_scalar(run)
        truth = to_scalar_convention(sim.truth.values).flat()
        for name, value in result.flat().items():
            if value is not None:
                assert value == pytest.approx(truth[name], rel=1e-7, abs=1e-4), name


def test_free_hand_data_gives_the_same_fit_as_the_angle_dwells():
    sim = static_run(2)
    with_angles = calibrate_scalar(sim.run)
    without = calibrate_scalar(free_hand(sim.run))
    assert len(without.extra["dwells"]) == 12 and "threshold_multiplier" in without.extra
    truth = to_scalar_convention(sim.truth.values).flat()
    for name, value in without.flat().items():
        if value is not None:
            sigma = without.flat_sigma()[name]
            assert abs(value - truth[name]) < 3.5 * sigma, name
            assert abs(value - with_angles.flat()[name]) < 0.5 * sigma, name


def test_counts_run_scales_K_and_W0_and_keeps_the_angles():
    """The fit does not care about the output unit: outputs x c give K x c, W0 x c, the same angles."""
    sim = static_run(3)
    c = 4096 / 174
    meta = replace(sim.run.meta, output_unit="counts", K_nominal_mV_per_g=(4096.0,) * 3,
                   W0_nominal_mV=(32768.0,) * 3)
    counts = RunData(sim.run.t, None, sim.run.outputs * c, meta)
    mv, ct = calibrate_scalar(free_hand(sim.run)), calibrate_scalar(counts)
    assert ct.extra["output_unit"] == "counts"
    for name, value in mv.flat().items():
        if value is None:
            assert ct.flat()[name] is None
        elif name.startswith(("K_", "W0_")):
            assert ct.flat()[name] == pytest.approx(value * c, rel=1e-9), name
        else:
            assert ct.flat()[name] == pytest.approx(value, abs=1e-6), name


def test_six_positions_are_too_few():
    sim = static_run(4, trajectory=StaticPlan.standard(6, dwell_s=20.0))
    needs_ten = r"found 6 dwell position\(s\); the scalar method needs at least 10"
    with pytest.raises(CalibrationInputError, match=needs_ten):
        calibrate_scalar(sim.run)


def test_gravity_directions_in_one_plane_are_refused():
    ups = [(np.cos(a), np.sin(a), 0.0) for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)]
    positions, lambda2 = [], 0.0
    for up in ups:
        lambda1, lambda2 = angles_for_up_direction(up, lambda2)
        positions.append((lambda1, lambda2))
    sim = static_run(5, trajectory=StaticPlan(tuple(positions), dwell_s=20.0))
    with pytest.raises(CalibrationInputError, match="must spread over the whole sphere"):
        calibrate_scalar(sim.run)


# --- real data: imu_tk's Xsens recording (../shared/peers/imu_tk, README.md there) ---

@pytest.fixture(scope="module")
def xsens(tmp_path_factory):
    if not (PEER / "xsens_acc.txt").exists():
        pytest.skip(f"peer data not found at {PEER.resolve()} (shared/ must sit beside the repository)")
    out = tmp_path_factory.mktemp("xsens") / "run.csv"
    assert main(["import", str(PEER / "xsens_acc.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "counts",
                 "--g", "9.81744", "--K-nominal", "4096", "--W0-nominal", "32768", "-o", str(out)]) == 0
    peer = json.loads((PEER / "peer_results.json").read_text())
    return read_run(out), peer


def peer_axes(peer):
    """imu_tk's x_cal = T K (raw - b) in m/s^2: rows of g (T K)^-1 are the axes in counts per g."""
    acc = peer["acc"]
    A = peer["settings"]["g_m_s2"] * np.linalg.inv(np.array(acc["T"]) @ np.diag(acc["K_m_s2_per_count"]))
    return np.linalg.norm(A, axis=1), np.array(acc["b_counts"]), acc["axis_angle_deviation_from_90deg_arcmin"]


IMU_TK_DETECTION = dict(init_still_s=50.0, window_samples=101, min_dwell_s=1.0, trim_s=0.0)


def test_detector_reproduces_imu_tk_threshold_and_intervals(xsens):
    run, peer = xsens
    mv = MovingVariance(run.t, run.outputs, init_still_s=50.0, window_samples=101)
    assert mv.init_samples == peer["settings"]["init_static_idx"][1] + 1
    assert mv.base == pytest.approx(peer["settings"]["norm_th_counts2"], rel=1e-6)
    found = {s["th_mult"]: len(mv.dwells(s["th_mult"], min_samples=100)) for s in peer["acc_sweep"]}
    assert found == {s["th_mult"]: s["intervals_used"] for s in peer["acc_sweep"]}


def test_scalar_fit_agrees_with_imu_tk_on_its_own_samples(xsens):
    """Same intervals (multiplier 6) and the same first 100 samples of each: the two fits share their
    data, so they must agree far inside the statistical uncertainty (only the cost differs:
    imu_tk fits each sample, we fit weighted means)."""
    run, peer = xsens
    result = calibrate_scalar(run, threshold_multiplier=6, first_samples=100, **IMU_TK_DETECTION)
    assert len(result.extra["dwells"]) == peer["acc"]["n_residuals"] // 100 == 38
    sens, bias, angles = peer_axes(peer)
    sigma = result.flat_sigma()
    assert (np.abs(axis_sensitivities(result.values) - sens) < 0.5 * np.array([sigma[f"K_{a}"] for a in "xyz"])).all()
    assert (np.abs(np.array(result.values.W0_mV) - bias) < 0.5 * np.array([sigma[f"W0_{a}"] for a in "xyz"])).all()
    ours = inter_axis_angles_arcmin(result.values)
    # to first order the pairs xy, xz, yz are alpha_x, -beta_x, gamma_y in the scalar convention
    for pair, name in (("xy", "alpha_x"), ("xz", "beta_x"), ("yz", "gamma_y")):
        assert abs(ours[pair] - angles[pair]) < 0.5 * sigma[name], pair


def test_scalar_fit_on_whole_dwells_agrees_with_imu_tk_within_the_data(xsens):
    """All samples of each dwell, multiplier swept: a different, larger sample than imu_tk's; the two
    estimates may differ by what the data allows, sqrt(sigma_100^2 + sigma_all^2), within 3 of it."""
    run, peer = xsens
    first = calibrate_scalar(run, first_samples=100, **IMU_TK_DETECTION).flat_sigma()
    whole = calibrate_scalar(run, **IMU_TK_DETECTION)
    sigma = whole.flat_sigma()
    allowed = {k: 3 * np.hypot(first[k], sigma[k]) for k in sigma if sigma[k] is not None}
    sens, bias, angles = peer_axes(peer)
    for k, axis in enumerate("xyz"):
        assert abs(axis_sensitivities(whole.values)[k] - sens[k]) < allowed[f"K_{axis}"]
        assert abs(whole.values.W0_mV[k] - bias[k]) < allowed[f"W0_{axis}"]
    ours = inter_axis_angles_arcmin(whole.values)
    for pair, name in (("xy", "alpha_x"), ("xz", "beta_x"), ("yz", "gamma_y")):
        assert abs(ours[pair] - angles[pair]) < allowed[name], pair
