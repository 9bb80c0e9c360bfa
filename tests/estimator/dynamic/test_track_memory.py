"""Big runs (issue 14): a pass that keeps no track holds its last step only, and the track
file of `calibrate --track` is streamed, so memory does not grow with the run's length
(the calibrator's use of them: test_dynamic_streaming.py)."""
import tracemalloc

import numpy as np
import pytest

from triadcal.estimator.dynamic.layout import parameter_names
from triadcal.estimator.dynamic.track import LatestStep, Regime, TrackCsvWriter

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
