"""The live buffer and the live estimate track: time order across wrap-around, rates across blocks, copies not views."""
import numpy as np
import pytest

from triadcal.app.session.live_buffer import LiveBuffer


def blocks(total, size, rate_hz=100.0):
    for start in range(0, total, size):
        t = np.arange(start, min(total, start + size)) / rate_hz
        yield t, np.column_stack([0.5 * t, -0.25 * t]), np.column_stack([t, 2 * t, 3 * t])


def test_keeps_the_newest_samples_in_time_order_with_rates_across_blocks():
    buffer = LiveBuffer(250)
    for block in blocks(1000, 37):
        buffer.append(*block)
    data = buffer.snapshot()
    assert data.shape == (250, 8)
    assert np.all(np.diff(data[:, 0]) > 0) and data[-1, 0] == pytest.approx(9.99)
    # lambda1 = 0.5 rad/s * t: its rate in deg/s everywhere, also at the block joints.
    assert np.allclose(data[:, 3], np.degrees(0.5)) and np.allclose(data[:, 4], np.degrees(-0.25))
    assert np.allclose(data[:, 5:8], data[:, [0]] * [1, 2, 3])


def test_a_block_larger_than_the_buffer_and_a_clear():
    buffer = LiveBuffer(100)
    buffer.append(*next(blocks(50, 50)))
    version = buffer.version
    t, a, w = next(blocks(330, 330))
    buffer.append(t + 1.0, a, w)
    data = buffer.snapshot()
    assert len(data) == 100 and data[0, 0] == pytest.approx(1.0 + 2.30) and buffer.version > version
    data[:] = 0  # a copy: the buffer is untouched
    assert buffer.snapshot()[-1, 0] == pytest.approx(1.0 + 3.29)
    buffer.clear()
    assert len(buffer.snapshot()) == 0


def test_live_estimate_track_version_never_repeats_after_a_clear():
    from types import SimpleNamespace

    from triadcal.app.session.report_units import DISPLAYED
    from triadcal.estimator.dynamic import EstimateTrack

    estimates = EstimateTrack(DISPLAYED)
    snap = SimpleNamespace(t_s=1.0, regime="still", values={"W0_x": 1500.0}, sigma={"W0_x": 0.1})
    estimates.add(snap)
    drawn = estimates.version
    estimates.clear()
    estimates.add(snap)  # as many snapshots as before: a redraw timer must still see a change
    assert estimates.version != drawn and len(estimates) == 1
    t, names, values, sigma = estimates.arrays()
    assert values[0, names.index("W0_x")] == 1500.0 and np.isnan(values[0, names.index("dR_x")])
