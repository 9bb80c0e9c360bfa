"""What a real link and a real device clock do to a stream, for the emulators.

A device samples and stamps on its OWN clock: device time = (1 + e) * true time + its
start reading, e its crystal's error. The link delivers each reading `latency_ms` plus a
non-negative random jitter after the device took it, never before an earlier reading:
order is kept, as on a UART, a USB pipe or a CAN bus. True time is the rig's simulated
clock. Only the streams, and a fault that ends one, are delayed; command replies go out at
once (what a stream's time stamps are worth is the question here, not a command's round trip).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LinkTiming:
    """A link's latency and jitter and its device's clock error and start reading."""

    latency_ms: float = 5.0
    jitter_ms: float = 2.0  # mean of the exponential jitter: most readings early, a few late
    clock_error_ppm: float = 80.0
    clock_start_s: float = 0.0  # the device clock's reading at true time 0

    def __post_init__(self):
        if self.latency_ms < 0 or self.jitter_ms < 0:
            raise ValueError(f"latency_ms and jitter_ms must be >= 0, got {self.latency_ms}, {self.jitter_ms}")
        if abs(self.clock_error_ppm) >= 1e5:
            raise ValueError(f"clock_error_ppm must be within +-1e5, got {self.clock_error_ppm}")


IDEAL = LinkTiming(0.0, 0.0, 0.0)  # a device on the rig's clock, a link without delay: exact timing


class DeviceClock:
    """The device's clock against true time."""

    def __init__(self, timing: LinkTiming):
        self._scale = 1.0 + timing.clock_error_ppm * 1e-6
        self._start = timing.clock_start_s

    def device_time(self, t_true):
        return self._scale * np.asarray(t_true, dtype=float) + self._start

    def true_time(self, t_device):
        return (np.asarray(t_device, dtype=float) - self._start) / self._scale


class DelayedDelivery:
    """Items (lines, frames, CAN messages) the device sent, held until the link delivers them."""

    def __init__(self, timing: LinkTiming, rng: np.random.Generator):
        self._delay_s = timing.latency_ms * 1e-3
        self._jitter_s = timing.jitter_ms * 1e-3
        self._rng = rng
        self._held: list[tuple[float, object]] = []
        self._last_arrival = -np.inf

    def send(self, t_taken, items) -> None:
        """Items taken at the true times t_taken (one each, ascending), queued for delivery."""
        jitter = self._rng.exponential(self._jitter_s, len(items)) if self._jitter_s > 0 else np.zeros(len(items))
        for t, item, extra in zip(np.asarray(t_taken, dtype=float), items, jitter):
            self._last_arrival = max(self._last_arrival, t + self._delay_s + extra)
            self._held.append((self._last_arrival, item))

    def arrived(self, now: float) -> list:
        """What the link has delivered by `now`, in order."""
        n = 0
        while n < len(self._held) and self._held[n][0] <= now:
            n += 1
        done, self._held = self._held[:n], self._held[n:]
        return [item for _, item in done]

    def clear(self) -> None:
        """A dropped link loses what was in flight."""
        self._held.clear()
