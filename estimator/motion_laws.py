"""Motion laws beyond one harmonic per axis: sums of harmonics, and constant-rate segments.

Both give, like HarmonicLaw, the readings of both axes and their rates and accelerations
at any times (`evaluate`), so the simulator, the Cramér–Rao bound, the runner and every
stand that follows set-points take them as they are. Both are smooth: rate and
acceleration are continuous.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .trajectory import Motion, start_envelope

Harmonic = tuple[float, float, float]   # amplitude (rad), period (s), phase (rad)
Segment = tuple[float, float]           # rate (rad/s), hold (s)


@dataclass(frozen=True)
class MultiHarmonicLaw:
    """lambda_i = e(tau) sum_j A_ij sin(2 pi tau / T_ij + phi_ij) after still_s, tau = t - still_s.

    The envelope e rises from 0 to 1 over ramp_s with a quintic, as HarmonicLaw's does.
    """

    harmonics1: tuple[Harmonic, ...]
    harmonics2: tuple[Harmonic, ...]
    still_s: float = 1.0
    motion_s: float = 30.0
    ramp_s: float = 10.0

    @property
    def duration_s(self) -> float:
        return self.still_s + self.motion_s

    def evaluate(self, t: npt.ArrayLike) -> Motion:
        t = np.asarray(t, dtype=float)
        moving, tau, (e, de, dde) = start_envelope(t, self.still_s, self.ramp_s)
        columns = []
        for harmonics in (self.harmonics1, self.harmonics2):
            x, dx, ddx = np.zeros_like(tau), np.zeros_like(tau), np.zeros_like(tau)
            for amplitude, period, phase in harmonics:
                w = 2 * np.pi / period
                s, c = np.sin(w * tau + phase), np.cos(w * tau + phase)
                x, dx, ddx = x + amplitude * s, dx + amplitude * w * c, ddx - amplitude * w**2 * s
            # product rule with the envelope
            columns.append([np.where(moving, v, 0.0)
                            for v in (e * x, de * x + e * dx, dde * x + 2 * de * dx + e * ddx)])
        angle, rate, acc = (np.stack([columns[0][k], columns[1][k]], axis=-1) for k in range(3))
        return Motion(t, angle, rate, acc)


def _cubic_step(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s = 3u^2 - 2u^3 (0 -> 1, zero slope at both ends), its integral and its derivative.

    A rate that changes along s has a continuous acceleration, peak 1.5 x the mean."""
    return 3 * u**2 - 2 * u**3, u**3 - u**4 / 2, 6 * u * (1 - u)


def transition_s(rate_change: float, acc: float) -> float:
    """How long a rate change takes along the cubic step at peak acceleration acc."""
    return 1.5 * abs(rate_change) / acc


@dataclass(frozen=True)
class SegmentLaw:
    """After still_s, each axis holds the rates of its segments in turn, for each one's hold time.

    Between segments (and from rest at the start, and to rest after the last one, which
    is then a dwell to the end) the rate changes along a cubic step at peak acceleration
    acc_rad_s2. A segment of rate 0 is a dwell. The run ends at still_s + motion_s
    wherever the segments are then.
    """

    segments1: tuple[Segment, ...]
    segments2: tuple[Segment, ...]
    acc_rad_s2: float
    still_s: float = 1.0
    motion_s: float = 30.0

    @property
    def duration_s(self) -> float:
        return self.still_s + self.motion_s

    def pieces(self, axis: int) -> np.ndarray:
        """Rows (start_s, length_s, rate_from, rate_to, angle_at_start) of one axis' motion."""
        rows, t, rate, angle = [], self.still_s, 0.0, 0.0
        for target, hold in (*(self.segments1, self.segments2)[axis], (0.0, np.inf)):
            change = transition_s(target - rate, self.acc_rad_s2)
            for length, to in ((change, target), (hold, target)):
                if length > 0:
                    rows.append((t, length, rate, to, angle))
                    if np.isfinite(length):
                        angle += length * (rate + to) / 2  # the cubic step's mean rate is the midpoint
                    t, rate = t + length, to
        return np.array(rows, dtype=float)

    def evaluate(self, t: npt.ArrayLike) -> Motion:
        t = np.asarray(t, dtype=float)
        columns = []
        for axis in (0, 1):
            p = self.pieces(axis)
            k = np.clip(np.searchsorted(p[:, 0], t, side="right") - 1, 0, len(p) - 1)
            start, length, r0, r1, a0 = p[k].T
            moving = t > self.still_s
            elapsed = np.where(moving, t - start, 0.0)
            length = np.where(np.isfinite(length), length, 1.0)  # the last dwell: no change, any length
            s, integral, ds = _cubic_step(np.clip(elapsed / length, 0.0, 1.0))
            change = r1 - r0
            angle = a0 + r0 * elapsed + length * change * integral
            rate = r0 + change * s
            acc = change * ds / length
            columns.append([np.where(moving, v, 0.0) for v in (angle, rate, acc)])
        angle, rate, acc = (np.stack([columns[0][k], columns[1][k]], axis=-1) for k in range(3))
        return Motion(t, angle, rate, acc)
