"""plugins/clock_map.py: a device clock's map onto the host's, through the earliest arrivals."""
import numpy as np
import pytest

from triadcal.plugins.clock_map import ClockMap, earliest_arrivals, fit_clock_map

LATENCY_S, JITTER_S = 5e-3, 2e-3


def stream(rate_hz, error_ppm, seconds=100.0, seed=0, start_s=1234.5):
    """(device stamps, host receive times) of a device `error_ppm` fast: true time is the host's,
    each reading delivered LATENCY_S plus exponential jitter later, in order."""
    rng = np.random.default_rng(seed)
    t_true = np.arange(0.0, seconds, 1.0 / rate_hz) + 20.0
    t_device = start_s + t_true * (1 + error_ppm * 1e-6)
    t_received = np.maximum.accumulate(t_true + LATENCY_S + rng.exponential(JITTER_S, len(t_true)))
    return t_device, t_received, t_true


@pytest.mark.parametrize("rate_hz", [100.0, 1000.0])
@pytest.mark.parametrize("error_ppm", [80.0, -250.0])
def test_the_map_recovers_rate_and_offset_despite_the_jitter(rate_hz, error_ppm):
    t_device, t_received, t_true = stream(rate_hz, error_ppm)
    clock_map = fit_clock_map(t_device, t_received)
    # host = device / (1 + e) + ...: the host runs -e fast against the device
    assert clock_map.rate * 1e6 == pytest.approx(1 / (1 + error_ppm * 1e-6) * 1e6 - 1e6, abs=2.0)
    error = clock_map.to_host(t_device) - (t_true + LATENCY_S)  # all the fit can know: the smallest latency
    assert np.abs(error).max() < 1e-4


def test_windows_where_the_host_stalled_are_not_on_the_envelope():
    t_device, t_received, t_true = stream(200.0, 80.0, seed=3)
    stalled = (t_true > 50.0) & (t_true < 58.0)  # eight seconds of readings delivered 30 ms late at best
    t_received = np.maximum.accumulate(np.where(stalled, t_received + 0.03, t_received))
    error = fit_clock_map(t_device, t_received).to_host(t_device) - (t_true + LATENCY_S)
    assert np.abs(error).max() < 1e-4


def test_each_window_keeps_its_fastest_reading():
    t, delay = earliest_arrivals([0.0, 0.5, 1.2, 1.7], [0.3, 0.6, 1.9, 1.8])
    assert t.tolist() == [0.5, 1.7] and delay == pytest.approx([0.1, 0.1])


def test_one_window_gives_the_offset_alone_and_the_map_inverts():
    clock_map = fit_clock_map([10.0, 10.1], [20.02, 20.11])
    assert clock_map.rate == 0.0 and clock_map.to_host(10.5) == pytest.approx(20.51)
    line = ClockMap(3.0, 100.0, 80e-6)
    assert line.to_device(line.to_host(np.array([0.0, 5000.0]))) == pytest.approx([0.0, 5000.0], abs=1e-9)
