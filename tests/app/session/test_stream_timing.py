"""The connect step's stream timing: rate against the nominal in ppm, latency spread, warning past 500 ppm."""
import numpy as np
import pytest

from triadcal.app.session.stream_timing import StreamCheck, nominal_rate_hz, stream_timing


def readings(error_ppm, seconds=5.0, rate_hz=200.0, seed=0):
    """Device stamps of a clock error_ppm fast, and their arrivals 5 ms plus exponential jitter later."""
    rng = np.random.default_rng(seed)
    t_true = np.arange(0.0, seconds, 1.0 / rate_hz) / (1 + error_ppm * 1e-6)  # sampled on the device's clock
    t_device = 77.0 + t_true * (1 + error_ppm * 1e-6)
    t_received = np.maximum.accumulate(t_true + 0.005 + rng.exponential(0.002, len(t_true)))
    return t_device, t_received


@pytest.mark.parametrize("error_ppm", [80.0, -900.0])
def test_the_rate_against_the_nominal_is_the_device_clocks_error(error_ppm):
    t_device, t_received = readings(error_ppm)
    timing = stream_timing(t_device, t_received, 0, 200.0)
    assert timing.rate_error_ppm == pytest.approx(error_ppm, abs=30.0)  # 5 s of 2 ms jitter
    assert 3.0 < timing.latency_spread_ms < 9.0  # the exponential's 95 % point, 6 ms
    assert nominal_rate_hz(t_device) == pytest.approx(200.0)


def test_lost_readings_count_for_the_rate():
    t_device, t_received = readings(0.0)
    keep = np.ones(len(t_device), bool)
    keep[100:110] = False
    timing = stream_timing(t_device[keep], t_received[keep], 10, 200.0)
    assert abs(timing.rate_error_ppm) < 30.0


def test_the_check_warns_past_500_ppm_and_not_below():
    good = stream_timing(*readings(80.0), 0, 200.0)
    bad = stream_timing(*readings(-900.0), 0, 200.0)

    def check(output, angle):
        return StreamCheck(5.0, 1000, 1000, 200.0, 200.0, (1.0, 1.0, 1.0), 0, output, angle)

    assert check(good, good).problems(200.0) == []
    (problem,) = check(good, bad).problems(200.0)
    assert problem.startswith("the angle stream runs -9") and "500 ppm" in problem
