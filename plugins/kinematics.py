"""What a stand's servo does over host time: moves, trajectories, holds and stops.

`StandTimeline` is itself a trajectory (estimator.trajectory.Trajectory) on the host's
time axis, so the simulator's VirtualRig evaluates the angle readings and the triad's
specific force along whatever the stand was commanded to do. The simulated stand, the
CANopen stand's driver and the wire-protocol emulators' stand (plugins.emulation.rig) plan
on it; `SetpointTrack` is the motion of drives that follow streamed set-points.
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


def check_trajectory(trajectory: Trajectory, limits: StandLimits) -> None:
    problems = limits.violations(trajectory)
    if problems:
        raise LimitError("the stand cannot run this trajectory: " + "; ".join(problems))


@dataclass(frozen=True)
class _Segment:
    start_s: float
    trajectory: Trajectory | None  # None: hold `hold_rad`
    hold_rad: tuple[float, float]
    kind: str  # "move", "trajectory" or "hold"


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
            # A command replaces whatever was planned from its time on (a trajectory queued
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

    def run_trajectory(self, t_s: float, trajectory: Trajectory, limits: StandLimits) -> float:
        """Start a trajectory at t_s (the stand must already be at its first position); returns its end."""
        check_trajectory(trajectory, limits)
        end = trajectory.evaluate(np.array([trajectory.duration_s])).angle[0]
        self._append(_Segment(t_s, trajectory, (float(end[0]), float(end[1])), "trajectory"))
        return t_s + trajectory.duration_s

    def start_trajectory(self, t_s: float, trajectory: Trajectory, limits: StandLimits) -> float:
        """Move to the trajectory's first position (if not there yet), then run it; returns its end."""
        start = tuple(float(a) for a in trajectory.evaluate(np.zeros(1)).angle[0])
        begin = t_s
        if np.max(np.abs(np.subtract(start, self.position(t_s)))) > 1e-9:
            begin = self.move_to(t_s, start, limits)
        return self.run_trajectory(begin, trajectory, limits)

    def follow(self, t_s: float, track: Trajectory) -> None:
        """From t_s on, follow a track of set-points a host streams (cyclic synchronous position);
        the drive, not the planner, watches its limits."""
        first = track.evaluate(np.zeros(1)).angle[0]  # held only if the track ends, which it does not
        self._append(_Segment(t_s, track, (float(first[0]), float(first[1])), "trajectory"))

    def final_until(self, now: float) -> float:
        """The latest time up to which the motion is final: `now`, or less while the stand
        follows a track whose latest set-points are still to come."""
        with self._lock:
            last = self._segments[-1].trajectory
        return min(now, last.final_until_s) if isinstance(last, SetpointTrack) else now

    def stop(self, t_s: float) -> None:
        """Hold where the stand is at t_s (an emergency stop: the servo brakes at once)."""
        self._append(_Segment(t_s, None, self.position(t_s), "hold"))

    def state(self, t_s: float) -> StandState:
        """MOVING, RUNNING (a trajectory) or IDLE at time t_s; faults are the stand's to add."""
        return {"move": StandState.MOVING, "trajectory": StandState.RUNNING}.get(self.activity(t_s), StandState.IDLE)

    def activity(self, t_s: float) -> str:
        """'move', 'trajectory' or 'hold' at time t_s."""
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


class SetpointTrack:
    """The motion of drives that follow set-points streamed at a fixed period (CiA 402 cyclic
    synchronous position): a C1 cubic through the set-points (rates from central differences,
    accelerations linear between second differences), holding the last one beyond it.
    A Trajectory whose end is open; set-points are appended while it is evaluated (thread-safe)."""

    duration_s = float("inf")

    def __init__(self, t0_s: float, period_s: float, first_rad):
        self.t0_s, self.period_s = float(t0_s), float(period_s)
        self._lock = threading.Lock()
        self._points = [tuple(map(float, first_rad))]

    def append(self, index: int, setpoint_rad) -> None:
        """The set-point for t0_s + index * period_s; the ones of skipped cycles lie on the line to it."""
        point = np.array(setpoint_rad, dtype=float)
        with self._lock:
            last, gap = np.array(self._points[-1]), index - (len(self._points) - 1)
            for k in range(1, max(gap, 1) + 1):
                self._points.append(tuple(last + (point - last) * k / max(gap, 1)))

    @property
    def final_until_s(self) -> float:
        """The motion up to here is final: each set-point's rate and acceleration need the next one's."""
        with self._lock:
            n = len(self._points)
        return self.t0_s + max(0, n - 2) * self.period_s

    def evaluate(self, t) -> Motion:
        """Local time: t = 0 is t0_s (the timeline evaluates a segment from its start)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        with self._lock:
            p = np.array(self._points)
        h, n = self.period_s, len(p)
        padded = np.vstack([p[:1], p, p[-1:]])
        v = (padded[2:] - padded[:-2]) / (2 * h)  # rate at each set-point
        a = (padded[2:] - 2 * padded[1:-1] + padded[:-2]) / h**2
        x = np.clip(t / h, 0.0, n - 1)
        i = np.minimum(x.astype(int), max(n - 2, 0))
        j = np.minimum(i + 1, n - 1)
        s = (x - i)[:, None]
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        angle = h00 * p[i] + h10 * h * v[i] + h01 * p[j] + h11 * h * v[j]
        beyond = ((t / h) > n - 1)[:, None]
        rate = np.where(beyond, 0.0, (1 - s) * v[i] + s * v[j])
        acc = np.where(beyond, 0.0, (1 - s) * a[i] + s * a[j])
        return Motion(t, angle, rate, acc)
