"""A device's clock mapped onto the host's, fitted from (device stamp, host receive time) pairs.

A reading stamped t_device by the device arrives at the host at
    t_received = host(t_device) + latency + jitter,  jitter >= 0,
and host(t) is a line: the device clock's offset and its rate error against the host's.
Jitter only ever delays, so the readings that came through fastest lie on the line plus
the link's smallest latency: the lower envelope. The fit keeps the earliest arrival of
each window of device time (`window_s`) and takes, of the lines below all of those, the
one closest to them (the linear-programming clock filter): a window whose readings all
came late (a stall of the host, a burst held in a buffer) cannot pull it up. What it
cannot know is the smallest latency itself: two devices' maps put their readings on the
host's time base each up to its own link's, and the difference remains for the filter
(METHOD.md section 9's offset).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WINDOW_S = 1.0


@dataclass(frozen=True)
class ClockMap:
    """host time = host_ref + (device time - device_ref) * (1 + rate)."""

    device_ref: float
    host_ref: float
    rate: float = 0.0  # how much faster the host's clock runs than the device's (1e-6 = 1 ppm)

    def to_host(self, t_device):
        return self.host_ref + (np.asarray(t_device, dtype=float) - self.device_ref) * (1.0 + self.rate)

    def to_device(self, t_host):
        return self.device_ref + (np.asarray(t_host, dtype=float) - self.host_ref) / (1.0 + self.rate)


def earliest_arrivals(t_device, t_received, window_s: float = WINDOW_S):
    """(device times, host-minus-device delays) of each window's fastest reading."""
    t_device, t_received = np.asarray(t_device, dtype=float), np.asarray(t_received, dtype=float)
    delay = t_received - t_device
    window = np.floor((t_device - t_device[0]) / window_s).astype(np.int64)
    order = np.lexsort((delay, window))  # by window, the fastest first
    first = order[np.r_[True, np.diff(window[order]) != 0]]
    return t_device[first], delay[first]


def lower_hull(t, delay) -> list[int]:
    """Indices of the lower convex hull of the points (t ascending), left to right."""
    hull: list[int] = []
    for i in range(len(t)):
        while len(hull) >= 2:
            a, b = hull[-2], hull[-1]
            # b is not below the chord from a to i: it is no corner of the lower hull
            if (delay[b] - delay[a]) * (t[i] - t[a]) >= (delay[i] - delay[a]) * (t[b] - t[a]):
                hull.pop()
            else:
                break
        hull.append(i)
    return hull


def line_through_envelope(t_device, delay) -> ClockMap:
    """The map along the lower envelope of the earliest arrivals: of the lines below every
    arrival, the one closest to them all (the lower hull's edge over their mean time), so
    that no arrival, however late, pulls it up."""
    t_device, delay = np.asarray(t_device, dtype=float), np.asarray(delay, dtype=float)
    order = np.argsort(t_device, kind="stable")
    t_device, delay = t_device[order], delay[order]
    ref = float(t_device[0])
    hull = lower_hull(t_device - ref, delay)
    if len(hull) < 2:
        return ClockMap(ref, ref + float(delay.min()))
    mean = float(np.mean(t_device))
    edge = next((k for k in range(len(hull) - 1) if t_device[hull[k + 1]] >= mean), len(hull) - 2)
    a, b = hull[edge], hull[edge + 1]
    slope = (delay[b] - delay[a]) / (t_device[b] - t_device[a])
    return ClockMap(ref, ref + float(delay[a] + slope * (ref - t_device[a])), float(slope))


def fit_clock_map(t_device, t_received, window_s: float = WINDOW_S) -> ClockMap:
    """The device clock -> host clock map of a whole stream of readings (at least one)."""
    if len(t_device) == 0:
        raise ValueError("a clock map needs at least one reading")
    return line_through_envelope(*earliest_arrivals(t_device, t_received, window_s))
