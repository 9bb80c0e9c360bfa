"""How a stream keeps time against the host, from its readings' raw stamps: the rate it
delivers on the host's clock against its nominal one, in ppm, and how much later than the
fastest its readings arrive. A device clock off by more than a crystal's 100 ppm, or a
link whose latency spreads over tens of ms, is worth a warning before a dynamic run.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from triadcal.plugins.clock_map import fit_clock_map

MAX_RATE_ERROR_PPM = 500.0


@dataclass(frozen=True)
class StreamTiming:
    nominal_hz: float
    rate_hz: float  # samples per second of the host's clock
    rate_error_ppm: float  # against the nominal rate
    latency_spread_ms: float  # 95 % of the readings arrive within this of the fastest

    def problem(self, stream: str) -> str | None:
        if abs(self.rate_error_ppm) <= MAX_RATE_ERROR_PPM:
            return None
        return (f"the {stream} runs {self.rate_error_ppm:+.0f} ppm off its nominal {self.nominal_hz:g} Hz "
                f"on the host's clock (more than {MAX_RATE_ERROR_PPM:g} ppm: a device clock that far off "
                f"needs its rate set or measured)")


def stream_timing(t_device, t_received, lost: int, nominal_hz: float) -> StreamTiming:
    """The timing of readings stamped t_device that arrived at t_received (>= 2 readings);
    `lost` readings in between count for the rate."""
    t_device, t_received = np.asarray(t_device, dtype=float), np.asarray(t_received, dtype=float)
    clock_map = fit_clock_map(t_device, t_received)
    span = float(clock_map.to_host(t_device[-1]) - clock_map.to_host(t_device[0]))
    rate = (len(t_device) - 1 + lost) / span if span > 0 else 0.0
    delay = t_received - clock_map.to_host(t_device)
    spread = float(np.percentile(delay, 95) - delay.min())
    return StreamTiming(nominal_hz, rate, (rate / nominal_hz - 1.0) * 1e6, spread * 1e3)


def nominal_rate_hz(t_device) -> float:
    """A stream's nominal rate, from its readings' spacing on the device's own clock."""
    steps = np.diff(np.asarray(t_device, dtype=float))
    step = float(np.median(steps)) if len(steps) else 0.0
    return 1.0 / step if step > 0 else 0.0
