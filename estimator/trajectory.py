"""Stand motions: what the stand's servo follows, in angle-sensor readings (rad).

A motion gives, at any times t, the readings of both axes and their first and second
time derivatives. The true angles are the readings plus the sensors' offsets; the
derivatives are the same. Every motion here is smooth: rate and acceleration are
continuous, since no stand jumps to 75 deg/s.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from .model import DEG


@dataclass(frozen=True)
class Motion:
    """Angles, rates and accelerations of both axes, each of shape (n, 2)."""

    t: np.ndarray
    angle: np.ndarray
    rate: np.ndarray
    acc: np.ndarray


class Trajectory(Protocol):
    @property
    def duration_s(self) -> float: ...

    def evaluate(self, t: np.ndarray) -> Motion: ...


def smoothstep5(u: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic 0->1 with zero first and second derivatives at both ends; returns s, s', s''."""
    u = np.clip(u, 0.0, 1.0)
    s = u**3 * (10 - 15 * u + 6 * u**2)
    ds = 30 * u**2 * (1 - u) ** 2
    dds = 60 * u * (1 - u) * (1 - 2 * u)
    return s, ds, dds


def start_envelope(t: np.ndarray, still_s: float, ramp_s: float
                   ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(moving, tau, (e, e', e'')): after still_s, tau = t - still_s, and the quintic envelope
    that rises from 0 to 1 over ramp_s, so that an oscillation starts with continuous rate and acceleration."""
    tau = t - still_s
    moving = tau > 0
    tau = np.where(moving, tau, 0.0)
    if ramp_s <= 0:
        return moving, tau, (np.ones_like(tau), np.zeros_like(tau), np.zeros_like(tau))
    e, de, dde = smoothstep5(tau / ramp_s)
    return moving, tau, (e, de / ramp_s, dde / ramp_s**2)


@dataclass(frozen=True)
class HarmonicLaw:
    """Seed eq. 9: lambda_i = A_i sin(2 pi t / T_i) after a still period.

    The amplitude envelope rises from 0 to 1 over ramp_s with a quintic, so that the
    rate and acceleration are continuous at the start of the oscillation.
    """

    A1_rad: float = 360 * DEG
    T1_s: float = 30.0
    A2_rad: float = 90 * DEG
    T2_s: float = 12.0
    still_s: float = 10.0
    oscillation_s: float = 90.0
    ramp_s: float = 15.0

    @property
    def duration_s(self) -> float:
        return self.still_s + self.oscillation_s

    def evaluate(self, t: npt.ArrayLike) -> Motion:
        t = np.asarray(t, dtype=float)
        moving, tau, (e, de, dde) = start_envelope(t, self.still_s, self.ramp_s)
        cols = []
        for amplitude, period in ((self.A1_rad, self.T1_s), (self.A2_rad, self.T2_s)):
            w = 2 * np.pi / period
            s, c = np.sin(w * tau), np.cos(w * tau)
            angle = amplitude * e * s
            rate = amplitude * (de * s + e * w * c)
            acc = amplitude * (dde * s + 2 * de * w * c - e * w**2 * s)
            cols.append([np.where(moving, x, 0.0) for x in (angle, rate, acc)])
        angle, rate, acc = (np.stack([cols[0][k], cols[1][k]], axis=-1) for k in range(3))
        return Motion(t, angle, rate, acc)


# Gravity directions (the up direction in frame 2) of the static plans. Each takes
# every axis through +g, -g and 0; the 12- and 24-position plans add directions
# between the axes, which excite the cross-coupling terms K_ij.
_FACES: list[tuple[int, ...]] = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
_EDGES_6: list[tuple[int, ...]] = [(1, 1, 0), (-1, 1, 0), (1, 0, 1), (-1, 0, -1), (0, 1, 1), (0, -1, 1)]


def _edges(i: int, j: int) -> list[tuple[int, ...]]:
    """The four directions halfway between axes i and j."""
    out = []
    for si in (1, -1):
        for sj in (1, -1):
            v = [0, 0, 0]
            v[i], v[j] = si, sj
            out.append(tuple(v))
    return out


_EDGES_12 = _edges(0, 1) + _edges(0, 2) + _edges(1, 2)
_CORNERS_6: list[tuple[int, ...]] = [(1, 1, 1), (-1, -1, -1), (1, -1, 1), (-1, 1, -1), (1, 1, -1), (-1, -1, 1)]

STATIC_PLANS: dict[int, list[tuple[int, ...]]] = {
    6: _FACES,
    12: _FACES + _EDGES_6,
    24: _FACES + _EDGES_12 + _CORNERS_6,
}


def angles_for_up_direction(up: npt.ArrayLike, previous_lambda2: float = 0.0) -> tuple[float, float]:
    """Stand angles (lambda1, lambda2) that put the unit vector `up` of frame 2 vertical.

    At rest, level, the up direction in frame 2 is (cos l1, sin l1 sin l2, sin l1 cos l2).
    When it is the x axis lambda2 is free; the previous one is kept to save a move.
    """
    u = np.asarray(up, dtype=float)
    u = u / np.linalg.norm(u)
    lambda1 = float(np.arccos(np.clip(u[0], -1.0, 1.0)))
    if np.hypot(u[1], u[2]) < 1e-12:
        return lambda1, previous_lambda2
    return lambda1, float(np.arctan2(u[1], u[2]))


STATIC_PLAN_KEY = "static_plan"   # the run sidecar's record of the plan a static run followed


@dataclass(frozen=True)
class StaticPlan:
    """Dwell at each position, then move to the next along a quintic."""

    positions_rad: tuple[tuple[float, float], ...]
    dwell_s: float = 60.0
    move_s: float = 6.0

    @classmethod
    def standard(cls, n_positions: int = 12, dwell_s: float = 60.0, move_s: float = 6.0) -> StaticPlan:
        if n_positions not in STATIC_PLANS:
            raise ValueError(f"static plans have {sorted(STATIC_PLANS)} positions, not {n_positions}")
        positions: list[tuple[float, float]]
        positions, lambda2 = [], 0.0
        for up in STATIC_PLANS[n_positions]:
            lambda1, lambda2 = angles_for_up_direction(up, lambda2)
            if positions:  # turn the platter the short way round
                lambda2 = positions[-1][1] + (lambda2 - positions[-1][1] + np.pi) % (2 * np.pi) - np.pi
            positions.append((lambda1, lambda2))
        return cls(tuple(positions), dwell_s, move_s)

    @property
    def duration_s(self) -> float:
        n = len(self.positions_rad)
        return n * self.dwell_s + (n - 1) * self.move_s

    def sidecar_entry(self) -> dict[str, float]:
        """What the run's sidecar keeps of the plan (key STATIC_PLAN_KEY): dwell detection sizes itself by it."""
        return {"positions": len(self.positions_rad), "dwell_s": self.dwell_s, "move_s": self.move_s}

    def dwell_intervals(self) -> list[tuple[float, float]]:
        """(start, end) of each dwell in seconds."""
        period = self.dwell_s + self.move_s
        return [(k * period, k * period + self.dwell_s) for k in range(len(self.positions_rad))]

    def evaluate(self, t: npt.ArrayLike) -> Motion:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        p = np.asarray(self.positions_rad, dtype=float)
        period = self.dwell_s + self.move_s
        k = np.clip(np.floor(t / period).astype(int), 0, len(p) - 1)
        nxt = np.minimum(k + 1, len(p) - 1)
        move_s = max(self.move_s, 1e-9)
        s, ds, dds = smoothstep5((t - k * period - self.dwell_s) / move_s)
        delta = p[nxt] - p[k]
        return Motion(t, p[k] + s[:, None] * delta, ds[:, None] * delta / move_s,
                      dds[:, None] * delta / move_s**2)


@dataclass(frozen=True)
class FunctionMotion:
    """Any motion given as a function t -> (lambda1, lambda2) in rad; derivatives numerically."""

    function: Callable[[np.ndarray], Sequence[np.ndarray]]
    duration_s: float
    step_s: float = 1e-3

    def _angles(self, t: np.ndarray) -> np.ndarray:
        a1, a2 = self.function(t)
        return np.stack(np.broadcast_arrays(np.asarray(a1, float), np.asarray(a2, float)), axis=-1)

    def evaluate(self, t: npt.ArrayLike) -> Motion:
        t = np.asarray(t, dtype=float)
        h = self.step_s
        before, now, after = self._angles(t - h), self._angles(t), self._angles(t + h)
        return Motion(t, now, (after - before) / (2 * h), (after - 2 * now + before) / h**2)


def peak_rate_and_acceleration(trajectory: Trajectory, rate_hz: float = 200.0) -> tuple[float, float]:
    """Largest |rate| (rad/s) and |acceleration| (rad/s^2) of either axis."""
    t = np.arange(0.0, trajectory.duration_s, 1.0 / rate_hz)
    motion = trajectory.evaluate(t)
    return float(np.abs(motion.rate).max()), float(np.abs(motion.acc).max())
