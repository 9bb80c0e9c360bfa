"""Big runs (issue 14): a pass that keeps no track holds its last step only, and the track
file of `calibrate --track` is streamed, so memory does not grow with the run's length."""
import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dynamic import DynamicCalibrator, DynamicOptions
from triadcal.estimator.dynamic.calibrator import calibrate_dynamic_blocks
from triadcal.estimator.dynamic.layout import parameter_names
from triadcal.estimator.dynamic.track import LatestStep, Regime, TrackCsvWriter
from triadcal.estimator.simulate import preset, simulate, with_overrides

NAMES = parameter_names(False)


def _growth_bytes(log, steps):
    """Memory still held after `steps` more appends than a first 100 (tracemalloc); each step's
    arrays are new, as the calibrator's are."""
    values = np.linspace(0.0, 1.0, len(NAMES))
    tracemalloc.start()
    try:
        for k in range(100 + steps):
            if k == 100:
                before = tracemalloc.get_traced_memory()[0]
            log.append(k * 0.01, Regime.OSCILLATION, values * 1.0, values * 2.0)
        return tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()


def test_a_log_without_a_track_holds_the_last_step_only(tmp_path):
    # A kept track grows by about 570 bytes a step (1000 steps: 570 kB); these by
    # none but a file's buffer.
    latest = LatestStep(NAMES)
    assert _growth_bytes(latest, 1000) < 20_000
    assert len(latest) == 1100
    t, regime, values, sigma = latest.last()
    assert t == pytest.approx(10.99) and regime is Regime.OSCILLATION and values[NAMES[-1]] == 1.0
    with open(tmp_path / "track.csv", "w", newline="") as out:
        assert _growth_bytes(TrackCsvWriter(out, NAMES), 1000) < 20_000
    assert len((tmp_path / "track.csv").read_text().splitlines()) == 1 + 1100


@pytest.fixture(scope="module")
def short_run():
    rng = np.random.default_rng(7)
    config = preset("table4-exp1", rng)
    config = replace(with_overrides(config, sample_rate_hz=200.0),
                     trajectory=replace(config.trajectory, still_s=3.0, oscillation_s=8.0, ramp_s=3.0))
    return simulate(config, rng).run


def _blocks(run, size=700):
    for start in range(0, run.samples, size):
        stop = start + size
        yield run.t[start:stop], run.angles_rad[start:stop], run.outputs[start:stop]


def test_the_streamed_track_file_is_the_kept_tracks_file(short_run, tmp_path):
    kept = DynamicCalibrator(short_run.meta, DynamicOptions(refine=False))
    for block in _blocks(short_run):
        kept.update(*block)
    kept.track.to_csv(tmp_path / "kept.csv")
    result = calibrate_dynamic_blocks(short_run.meta, lambda: _blocks(short_run), track_csv=tmp_path / "streamed.csv")
    assert (tmp_path / "streamed.csv").read_text() == (tmp_path / "kept.csv").read_text()
    # The refinement pass, which keeps no track, counts its steps all the same.
    assert result.extra["filter"]["steps"] == len(kept.track) > 100


def test_a_run_that_fails_half_way_leaves_no_track_file(short_run, tmp_path):
    def blocks():
        yield from list(_blocks(short_run))[:5]
        raise ValueError("row 3502: not a number")

    with pytest.raises(ValueError, match="row 3502"):
        calibrate_dynamic_blocks(short_run.meta, blocks, track_csv=tmp_path / "track.csv")
    assert list(tmp_path.iterdir()) == []
