"""What a simulated stand's servo does over host time: moves, profiles, holds and stops.

`StandTimeline` is itself a trajectory (estimator.trajectory.Trajectory) on the host's
time axis, so the simulator's VirtualRig evaluates the angle readings and the triad's
specific force along whatever the stand was commanded to do. The simulated stand and
the wire-protocol emulators' stand (plugins.emulation.rig) both plan on it.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from triadcal.estimator.trajectory import Motion, StaticPlan, Trajectory
from triadcal.plugins.api import LimitError, StandLimits, StandState

# Peaks of the quintic smoothstep over a move of length d and duration T:
# rate 15/8 d/T, acceleration 10/sqrt(3) d/T^2.
_QUINTIC_PEAK_RATE = 15.0 / 8.0
_QUINTIC_PEAK_ACC = 10.0 / np.sqrt(3.0)
MIN_MOVE_S = 0.1


def smooth_move(start_rad, target_rad, limits: StandLimits) -> StaticPlan:
    """A quintic move of both axes from start to target, as fast as the stand's peak
    rate and acceleration allow (and no shorter than MIN_MOVE_S)."""
    if problems := limits.position_violations(*target_rad):
        raise LimitError("; ".join(problems))
    distance = float(np.max(np.abs(np.subtract(target_rad, start_rad))))
    duration = max(MIN_MOVE_S, _QUINTIC_PEAK_RATE * distance / limits.peak_rate_rad_s,
                   np.sqrt(_QUINTIC_PEAK_ACC * distance / limits.peak_acc_rad_s2))
    positions = (tuple(map(float, start_rad)), tuple(map(float, target_rad)))
    return StaticPlan(positions, dwell_s=0.0, move_s=duration)


def check_profile(profile: Trajectory, limits: StandLimits) -> None:
    problems = limits.violations(profile)
    if problems:
        raise LimitError("the stand cannot run this profile: " + "; ".join(problems))


@dataclass(frozen=True)
class _Segment:
    start_s: float
    trajectory: Trajectory | None  # None: hold `hold_rad`
    hold_rad: tuple[float, float]
    kind: str  # "move", "profile" or "hold"


class StandTimeline:
    """The stand's commanded motion on host time: a list of segments, the last one
    holding its end position forever. Thread-safe: a driver thread may command it
    while another evaluates it."""

    def __init__(self, start_s: float, position_rad=(0.0, 0.0)):
        self._lock = threading.Lock()
        self._segments = [_Segment(start_s, None, tuple(map(float, position_rad)), "hold")]

    @property
    def duration_s(self) -> float:  # the Trajectory protocol; the timeline never ends
        return float("inf")

    def _append(self, segment: _Segment) -> None:
        with self._lock:
            # A command replaces whatever was planned from its time on (a profile queued
            # behind the move to its start, which a stop cancels); none starts before the timeline.
            start = max(segment.start_s, self._segments[0].start_s)
            kept = [s for s in self._segments if s.start_s < start] or self._segments[:1]
            self._segments = kept + [_Segment(start, segment.trajectory, segment.hold_rad, segment.kind)]

    def position(self, t_s: float) -> tuple[float, float]:
        angle = self.evaluate(np.array([t_s])).angle[0]
        return float(angle[0]), float(angle[1])

    def move_to(self, t_s: float, target_rad, limits: StandLimits) -> float:
        """Start a smooth move at t_s; returns when it ends."""
        move = smooth_move(self.position(t_s), target_rad, limits)
        self._append(_Segment(t_s, move, tuple(map(float, target_rad)), "move"))
        return t_s + move.duration_s

    def run_profile(self, t_s: float, profile: Trajectory, limits: StandLimits) -> float:
        """Start a profile at t_s (the stand must already be at its first position); returns its end."""
        check_profile(profile, limits)
        end = profile.evaluate(np.array([profile.duration_s])).angle[0]
        self._append(_Segment(t_s, profile, (float(end[0]), float(end[1])), "profile"))
        return t_s + profile.duration_s

    def stop(self, t_s: float) -> None:
        """Hold where the stand is at t_s (an emergency stop: the servo brakes at once)."""
        self._append(_Segment(t_s, None, self.position(t_s), "hold"))

    def state(self, t_s: float) -> StandState:
        """MOVING, RUNNING (a profile) or IDLE at time t_s; faults are the stand's to add."""
        return {"move": StandState.MOVING, "profile": StandState.RUNNING}.get(self.activity(t_s), StandState.IDLE)

    def activity(self, t_s: float) -> str:
        """'move', 'profile' or 'hold' at time t_s."""
        with self._lock:
            segments = list(self._segments)
        for seg in reversed(segments):
            if seg.start_s <= t_s:
                if seg.trajectory is not None and t_s - seg.start_s < seg.trajectory.duration_s:
                    return seg.kind
                return "hold"
        return "hold"

    def evaluate(self, t) -> Motion:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        with self._lock:
            segments = list(self._segments)
        angle, rate, acc = np.zeros((len(t), 2)), np.zeros((len(t), 2)), np.zeros((len(t), 2))
        starts = np.array([s.start_s for s in segments])
        index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)
        for k in np.unique(index):
            seg, mask = segments[k], index == k
            local = t[mask] - seg.start_s
            if seg.trajectory is None:
                angle[mask] = seg.hold_rad
                continue
            running = local < seg.trajectory.duration_s
            motion = seg.trajectory.evaluate(np.where(running, np.maximum(local, 0.0), 0.0))
            angle[mask] = np.where(running[:, None], motion.angle, seg.hold_rad)
            rate[mask] = np.where(running[:, None], motion.rate, 0.0)
            acc[mask] = np.where(running[:, None], motion.acc, 0.0)
        return Motion(t, angle, rate, acc)
