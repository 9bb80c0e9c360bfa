"""Streaming: chunks of any size give the same estimates; gaps in the stream are handled."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dynamic import DynamicCalibrator, DynamicOptions, calibrate_dynamic
from triadcal.estimator.dynamic.calibrator import calibrate_dynamic_blocks
from triadcal.estimator.results import ParameterSet
from triadcal.estimator.runfile import RunData, RunFileError
from triadcal.estimator.simulate import preset, simulate, with_overrides


def _stream(run, chunk, options=DynamicOptions(refine=False)):
    cal = DynamicCalibrator(run.meta, options)
    snapshots = []
    for start in range(0, run.samples, chunk):
        stop = start + chunk
        snap = cal.update(run.t[start:stop], run.angles_rad[start:stop], run.outputs[start:stop])
        snapshots.append(snap)
    return cal, snapshots


@pytest.fixture(scope="module")
def short_run():
    rng = np.random.default_rng(7)
    config = preset("table4-exp1", rng)
    config = replace(with_overrides(config, sample_rate_hz=200.0),
                     trajectory=replace(config.trajectory, still_s=3.0, oscillation_s=12.0, ramp_s=4.0))
    return simulate(config, rng)


def test_chunk_size_does_not_change_the_estimates(short_run):
    run = short_run.run
    whole, _ = _stream(run, run.samples)
    for chunk in (1, 3, 137):
        cal, snapshots = _stream(run, chunk)
        assert np.array_equal(cal.track.t, whole.track.t)
        assert np.allclose(cal.track.values, whole.track.values, rtol=1e-10, atol=1e-9)
        assert np.allclose(cal.track.sigma, whole.track.sigma, rtol=1e-9, atol=1e-12)
        # One snapshot per update that ran a filter step, None otherwise.
        assert any(s is None for s in snapshots) == (chunk < run.samples / len(whole.track))
    assert len(whole.track) > 500


def test_snapshot_names_units_and_regimes(short_run):
    run = short_run.run
    cal, snapshots = _stream(run, 100)
    snaps = [s for s in snapshots if s is not None]
    names = set(ParameterSet((0, 0, 0), (0, 0, 0), {}, None, {}, (0, 0, 0), {}).flat())
    assert set(snaps[-1].values) <= names and len(snaps[-1].values) == 20   # 18 and the timing
    assert snaps[0].regime == "still" and snaps[-1].regime == "oscillation"
    # Report units: K in mV/g near 174, W0 in mV near 1500; sigmas shrink as the motion excites the model.
    assert 170 < snaps[-1].values["K_x"] < 178 and 1490 < snaps[-1].values["W0_x"] < 1510
    assert snaps[-1].sigma["dR_x"] < 0.7 * snaps[0].sigma["dR_x"]    # dR shows only in motion
    assert all(s2.t_s > s1.t_s for s1, s2 in zip(snaps, snaps[1:]))


def test_history_csv_has_value_and_sigma_per_step(short_run, tmp_path):
    cal, _ = _stream(short_run.run, 500)
    cal.track.to_csv(tmp_path / "h.csv")
    lines = (tmp_path / "h.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[:3] == ["t_s", "regime", "delta_psi"] and "sigma_K_z" in header
    assert len(lines) == len(cal.track) + 1
    last = dict(zip(header, lines[-1].split(",")))
    assert float(last["K_y"]) == pytest.approx(cal.track.values[-1, cal.track.names.index("K_y")])


def test_missing_samples_in_the_stream(simulated_run, normalised_errors):
    sim = simulated_run(seed=11, sample_rate_hz=500.0, oscillation_s=40.0)
    run = sim.run
    rng = np.random.default_rng(1)
    keep = rng.random(run.samples) > 0.03          # 3 % of the samples lost at random ...
    keep[8000:8200] = False                        # ... and a 0.4 s dropout during the oscillation
    gappy = RunData(run.t[keep], run.angles_rad[keep], run.outputs[keep], run.meta)
    full = calibrate_dynamic(run)
    result = calibrate_dynamic(gappy)
    errors = normalised_errors(result, sim.truth)
    assert max(abs(e) for e in errors.values()) < 3.5, errors
    # The lost data cost about their share of the information, no more.
    ratio = np.array([result.flat_sigma()[k] / full.flat_sigma()[k] for k in errors])
    assert np.all(ratio > 0.99) and np.all(ratio < 1.1)


def test_bad_chunks_are_refused_with_a_message(short_run):
    run = short_run.run
    cal = DynamicCalibrator(run.meta)
    cal.update(run.t[:10], run.angles_rad[:10], run.outputs[:10])
    with pytest.raises(ValueError, match="increase"):
        cal.update(run.t[5:20], run.angles_rad[5:20], run.outputs[5:20])
    with pytest.raises(ValueError, match="lengths"):
        cal.update(run.t[20:30], run.angles_rad[20:29], run.outputs[20:30])
    assert cal.update(run.t[:0], run.angles_rad[:0], run.outputs[:0]) is None


def test_a_run_without_angle_readings_is_refused(short_run):
    run = short_run.run
    with pytest.raises(RunFileError, match="no angle readings"):
        calibrate_dynamic(RunData(run.t, None, run.outputs, run.meta))


def _blocks(run, size=700):
    for start in range(0, run.samples, size):
        stop = start + size
        yield run.t[start:stop], run.angles_rad[start:stop], run.outputs[start:stop]


def test_the_streamed_track_file_is_the_kept_tracks_file(short_run, tmp_path):
    run = short_run.run.slice(0, 1600)  # 8 s: still, then the start of the oscillation
    kept = DynamicCalibrator(run.meta, DynamicOptions(refine=False))
    for block in _blocks(run):
        kept.update(*block)
    kept.track.to_csv(tmp_path / "kept.csv")
    result = calibrate_dynamic_blocks(run.meta, lambda: _blocks(run), DynamicOptions(refine=False),
                                      track_csv=tmp_path / "streamed.csv")
    assert (tmp_path / "streamed.csv").read_text() == (tmp_path / "kept.csv").read_text()
    # The streaming log keeps only the last step, and counts them all.
    assert result.extra["filter"]["steps"] == len(kept.track) > 100
    assert result.flat() == kept.live_result().flat()


def test_a_run_that_fails_half_way_leaves_no_track_file(short_run, tmp_path):
    run = short_run.run

    def blocks():
        yield from list(_blocks(run))[:2]  # 7 s: the filter has been stepping (and writing) for 6 s
        raise ValueError("row 2102: not a number")

    with pytest.raises(ValueError, match="row 2102"):
        calibrate_dynamic_blocks(run.meta, blocks, track_csv=tmp_path / "track.csv")
    assert list(tmp_path.iterdir()) == []
