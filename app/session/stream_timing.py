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


@dataclass(frozen=True)
class StreamCheck:
    """What the connect-and-check step shows: both streams alive, their rates, the noise."""

    seconds: float
    output_samples: int
    angle_samples: int
    output_rate_hz: float
    angle_rate_hz: float
    noise_mg: tuple[float, float, float]  # standard deviation at rest, per axis
    lost: int
    output_timing: StreamTiming | None = None  # None: too few readings to tell
    angle_timing: StreamTiming | None = None

    @property
    def alive(self) -> bool:
        return self.output_samples > 1 and self.angle_samples > 1

    def problems(self, nominal_rate_hz: float, max_noise_mg: float = 50.0) -> list[str]:
        out = []
        if self.output_samples <= 1:
            out.append("the accelerometer stream sent no samples")
        if self.angle_samples <= 1:
            out.append("the stand's angle stream sent no readings")
        if self.output_samples > 1 and abs(self.output_rate_hz / nominal_rate_hz - 1) > 0.05:
            out.append(f"sample rate {self.output_rate_hz:.1f} Hz differs from the module's "
                       f"{nominal_rate_hz:.1f} Hz by more than 5 %")
        for stream, timing in (("accelerometer stream", self.output_timing), ("angle stream", self.angle_timing)):
            if timing is not None and (problem := timing.problem(stream)):
                out.append(problem)
        if any(n > max_noise_mg for n in self.noise_mg):
            out.append(f"noise {max(self.noise_mg):.1f} mg exceeds {max_noise_mg:g} mg: is the stand still?")
        return out
