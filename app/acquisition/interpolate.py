"""Angle readings resampled at the accelerometer's sample times (docs/acquisition.md).

Linear interpolation between the two readings that bracket each sample. Its error is
at most h^2/8 times the peak angular acceleration for a reading interval h: 1.1 arcsec
for the dynamic law at 100 Hz telemetry (docs/acquisition.md has the figures).
Readings are unwrapped first, so a stand that reports angles modulo 360 deg does not
interpolate across the jump.
"""
from __future__ import annotations

import numpy as np


class AngleTrack:
    """The recent angle readings of one stream, unwrapped, for interpolation at later times."""

    def __init__(self):
        self.t = np.empty(0)
        self.angles = np.empty((0, 2))
        self._last_raw: np.ndarray | None = None
        self.rejected = 0  # readings not later than the one before (a driver's clock stepped back)

    def push(self, t: np.ndarray, angles: np.ndarray) -> None:
        t, angles = np.asarray(t, float), np.asarray(angles, float).reshape(-1, 2)
        if len(t) == 0:
            return
        latest = self.t[-1] if len(self.t) else -np.inf
        keep = t > np.maximum.accumulate(np.concatenate([[latest], t[:-1]]))
        self.rejected += int(np.count_nonzero(~keep))
        t, angles = t[keep], angles[keep]
        if len(t) == 0:
            return
        if self._last_raw is None:
            unwrapped = np.unwrap(angles, axis=0)
        else:
            previous = self.angles[-1] if len(self.angles) else self._last_raw
            joined = np.unwrap(np.vstack([self._last_raw, angles]), axis=0)[1:]
            unwrapped = joined + (previous - self._last_raw)
        self._last_raw = angles[-1]
        self.t = np.concatenate([self.t, t])
        self.angles = np.vstack([self.angles, unwrapped])

    @property
    def first_s(self) -> float:
        return float(self.t[0]) if len(self.t) else np.inf

    @property
    def last_s(self) -> float:
        return float(self.t[-1]) if len(self.t) else -np.inf

    def at(self, t: np.ndarray) -> np.ndarray:
        """Angles (n, 2) at times inside [first_s, last_s]."""
        return interpolate_angles(self.t, self.angles, t)

    def forget_before(self, t_s: float) -> None:
        """Drop readings no longer needed for times >= t_s (keeps the one that brackets t_s)."""
        cut = max(int(np.searchsorted(self.t, t_s, side="right")) - 1, 0)
        if cut:
            self.t, self.angles = self.t[cut:], self.angles[cut:]


def interpolate_angles(t_readings: np.ndarray, angles: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of unwrapped readings (m, 2) taken at increasing t_readings."""
    t = np.asarray(t, float)
    return np.stack([np.interp(t, t_readings, angles[:, k]) for k in range(2)], axis=-1)
