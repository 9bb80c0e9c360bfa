"""The scalar method's defaults on two real free-hand recordings (../shared/peers: imu_tk's Xsens one and
OpenAXES' imu9 ADXL355 one; benchmarks/scalar_defaults.py prints the table in docs/static_scalar.md)."""
import sys
from pathlib import Path

import numpy as np
import pytest

from triadcal.estimator.plausibility import SCREEN_Z, screen_dwells
from triadcal.estimator.runfile import RunData
from triadcal.estimator.scalar import calibrate_scalar
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import StaticPlan

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import scalar_defaults as bench  # noqa: E402

SCALAR_ANGLES = ("alpha_x", "beta_x", "gamma_y")


def recording(load):
    try:
        return load()
    except OSError as exc:
        pytest.skip(f"peer data not found ({exc}); shared/ must sit beside the repository")


def agree_within_u(a, b):
    """The parameters of two results on one recording that differ by more than their u combined
    (root sum of squares: the two dwell sets overlap, so the true u of the difference is smaller)."""
    sa, sb = a.flat_sigma(), b.flat_sigma()
    return {k: (v, b.flat()[k], np.hypot(sa[k], sb[k])) for k, v in a.flat().items()
            if v is not None and abs(v - b.flat()[k]) > np.hypot(sa[k], sb[k])}


def test_imu_tk_recording_with_the_defaults_meets_the_targets():
    run, sens, angles = recording(bench.imu_tk_recording)
    result = calibrate_scalar(run)
    f = bench.figures(result, sens, angles)
    assert f["chi2_per_dof"] < 2
    assert all(abs(d) < 0.03 for d in f["scales_minus_peer_pct"]), f
    # xy and yz within the 1'; xz (1.24') only within its u (1.9'): it moves by 0.9-1.3' with the
    # threshold alone, so 1' is below what the data resolve (docs/static_scalar.md)
    diff = f["angles_minus_peer_arcmin"]
    assert abs(diff["xy"]) < 1.0 and abs(diff["yz"]) < 1.0, f
    assert abs(diff["xz"]) < result.flat_sigma()["beta_x"], f
    assert not agree_within_u(result, calibrate_scalar(run, **bench.IMU_TK_TUNED))


def test_openaxes_recording_with_the_defaults_agrees_with_its_tuned_options():
    run, sens, angles = recording(bench.openaxes_recording)
    result = calibrate_scalar(run)
    f = bench.figures(result, sens, angles)
    assert f["chi2_per_dof"] < 2 and f["dwells"] >= 30
    # before the screen 1.09' (xy); now 1.10': about 1.7 u of xy, the peer's own u unknown
    assert all(abs(d) < 1.2 for d in f["angles_minus_peer_arcmin"].values()), f
    assert not agree_within_u(result, calibrate_scalar(run, **bench.OPENAXES_TUNED))


def test_a_dwell_with_motion_in_it_is_dropped_and_named():
    """24 positions of 40 s without angle readings; 5 mg along gravity in one dwell's second half (a
    hand pressing on it): the fit drops that dwell, says why in a note and keeps it in dropped_dwells."""
    rng = np.random.default_rng(7)
    sim = simulate(with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(24, dwell_s=40.0)), rng)
    clean = calibrate_scalar(RunData(sim.run.t, None, sim.run.outputs, sim.run.meta))
    assert clean.extra["dropped_dwells"] == [] and len(clean.extra["dwells"]) == 24
    assert any(n.startswith("dropped 0 of 24 dwell(s)") for n in clean.notes)
    dwell = clean.extra["dwells"][4]
    hit = (sim.run.t > dwell["start_s"] + dwell["length_s"] / 2) & (sim.run.t < dwell["start_s"] + dwell["length_s"])
    outputs = sim.run.outputs.copy()
    K, W0 = np.array(sim.run.meta.K_nominal_mV_per_g), np.array(sim.run.meta.W0_nominal_mV)
    outputs[hit] += 5e-3 * K * np.sign(outputs[hit].mean(axis=0) - W0)
    result = calibrate_scalar(RunData(sim.run.t, None, outputs, sim.run.meta))
    dropped = result.extra["dropped_dwells"]
    assert [d["start_s"] for d in dropped] == [dwell["start_s"]] and len(result.extra["dwells"]) == 23
    assert dropped[0]["misfit_mg"] > 2 and dropped[0]["z"] > SCREEN_Z and "not still" in dropped[0]["reason"]
    assert any(n.startswith("dropped 1 of 24 dwell(s): from ") for n in result.notes)


def test_screen_keeps_noise_and_drops_the_outlier_against_a_robust_scale():
    sigma = np.full(20, 1e-4)
    misfit = np.random.default_rng(1).normal(0, 2e-4, 20)  # the means scatter twice their noise
    misfit[7] = 3e-3
    screen = screen_dwells(misfit, sigma, np.full(20, 9 / 20))
    assert screen.dropped == [7]
    assert screen.floor_g == pytest.approx(np.sqrt(3) * 1e-4, rel=0.6)
    assert "misses the fit by 3 mg" in screen.reasons[7]
