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


def test_rates_of_interpolated_readings_are_smooth_not_a_staircase():
    """Angles read at 100 Hz and interpolated to 1 kHz samples: the rate follows the true one
    (lagging half the difference span) instead of stepping once per reading."""
    from triadcal.app.session.live_buffer import RATE_SPAN_S

    readings_t = np.arange(0.0, 2.0001, 0.01)
    t = np.arange(0.0, 2.0, 0.001)
    omega, amplitude = 2 * np.pi * 0.5, np.radians(30.0)
    angle = np.interp(t, readings_t, amplitude * np.sin(omega * readings_t))
    buffer = LiveBuffer(5000)
    for start in range(0, len(t), 37):
        part = slice(start, start + 37)
        buffer.append(t[part], np.column_stack([angle[part], -angle[part]]), np.zeros((len(t[part]), 3)))
    data = buffer.snapshot()[100:]
    true_rate = np.degrees(amplitude * omega * np.cos(omega * (data[:, 0] - RATE_SPAN_S / 2)))
    peak = np.degrees(amplitude * omega)
    assert np.max(np.abs(data[:, 3] - true_rate)) < 0.01 * peak
    assert np.allclose(data[:, 4], -data[:, 3])
    # A staircase jumps by up to peak * omega * 10 ms once per reading; these steps are five times smaller.
    assert np.max(np.abs(np.diff(data[:, 3]))) < 0.2 * peak * omega * 0.01
