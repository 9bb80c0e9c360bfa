"""The emulated rig: one simulated stand (its firmware's motion planner) and the triad on
its platter, shared by the wire-protocol emulators so the module sees the motion the
stand executes. Physics comes from estimator.simulate.VirtualRig; time is simulated,
at real-time pace or faster (time_scale), never read from anywhere else.
"""
from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, replace

import numpy as np

from estimator.model import DEG
from estimator.simulate import SimulationConfig, VirtualRig
from estimator.trajectory import Motion, StaticPlan, Trajectory
from plugins.api import LimitError, StandLimits, StandState

log = logging.getLogger(__name__)

DEFAULT_LIMITS = StandLimits(peak_rate_rad_s=90 * DEG, peak_acc_rad_s2=120 * DEG)
# Simulated seconds a stream catches up at most after a stall of the polling thread; older
# samples are skipped (the sequence gap shows them as lost). Generous: a loaded test machine
# at 25x real time stalls for 0.1 s now and then.
MAX_BACKLOG_S = 30.0


class SimClock:
    """Simulated seconds since creation: the monotonic wall clock times time_scale."""

    def __init__(self, time_scale: float = 1.0, wall=time.monotonic):
        if time_scale <= 0:
            raise ValueError(f"time_scale must be positive, got {time_scale}")
        self.time_scale, self._wall = time_scale, wall
        self._start = wall()

    def now(self) -> float:
        return (self._wall() - self._start) * self.time_scale


@dataclass(frozen=True)
class Hold:
    """Standing still at one reading."""
    angle: tuple[float, float]
    duration_s: float = 0.0

    def evaluate(self, t) -> Motion:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        zeros = np.zeros((len(t), 2))
        return Motion(t, np.broadcast_to(np.asarray(self.angle, float), (len(t), 2)).copy(), zeros, zeros.copy())


class StandTimeline:
    """What the stand's servo follows, in readings: motions appended as commands arrive.

    A motion starting at t0 replaces everything from t0 on; after its end the final
    reading is held. It is a Trajectory, so VirtualRig evaluates it like any other.
    """

    def __init__(self, start=(0.0, 0.0)):
        self._segments: list[tuple[float, Trajectory]] = [(0.0, Hold(tuple(start)))]

    @property
    def duration_s(self) -> float:
        t0, motion = self._segments[-1]
        return t0 + motion.duration_s

    def append(self, t0: float, motion: Trajectory) -> None:
        self._segments = [s for s in self._segments if s[0] < t0] or self._segments[:1]
        self._segments.append((t0, motion))

    def evaluate(self, t) -> Motion:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        angle, rate, acc = np.zeros((len(t), 2)), np.zeros((len(t), 2)), np.zeros((len(t), 2))
        starts = [s[0] for s in self._segments] + [np.inf]
        for k, (t0, motion) in enumerate(self._segments):
            mask = (t >= t0) & (t < starts[k + 1]) if k else t < starts[1]
            if not mask.any():
                continue
            tau = t[mask] - t0
            inside = tau <= motion.duration_s
            m = motion.evaluate(np.clip(tau, 0.0, motion.duration_s))
            angle[mask] = m.angle
            rate[mask] = np.where(inside[:, None], m.rate, 0.0)
            acc[mask] = np.where(inside[:, None], m.acc, 0.0)
        return Motion(t, angle, rate, acc)

    def angle_at(self, t: float) -> tuple[float, float]:
        a = self.evaluate([t]).angle[0]
        return float(a[0]), float(a[1])


class Rejected(Exception):
    """A command the emulated stand refuses; `kind` is range, rate, acc or fault."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


def quintic_move(start, target, limits: StandLimits) -> StaticPlan:
    """The quickest quintic move within the limits (its peak rate is 1.875 D/T, its peak
    acceleration 5.77 D/T^2 for a distance D in time T), at least 0.1 s."""
    distance = float(np.max(np.abs(np.subtract(target, start))))
    duration = max(1.875 * distance / limits.peak_rate_rad_s, np.sqrt(5.7735 * distance / limits.peak_acc_rad_s2), 0.1)
    return StaticPlan((tuple(start), tuple(target)), dwell_s=0.0, move_s=duration * 1.01)


class EmulatedStand:
    """The stand's firmware: checks commands against its limits and plans the motion."""

    def __init__(self, timeline: StandTimeline, limits: StandLimits = DEFAULT_LIMITS):
        self.timeline, self.limits = timeline, limits
        self.fault: str | None = None  # the protocol's fault code, latched until cleared
        self._moving_until = 0.0
        self._running = (0.0, 0.0)  # start, end of the profile

    def state(self, now: float) -> StandState:
        if self.fault is not None:
            return StandState.FAULT
        if now < self._moving_until:
            return StandState.MOVING
        if self._running[0] <= now < self._running[1]:
            return StandState.RUNNING
        return StandState.IDLE

    def move_to(self, now: float, target) -> float:
        """Starts a move; returns its duration."""
        self._refuse_in_fault()
        try:
            self.limits.check_position(*target)
        except LimitError as exc:
            raise Rejected("range", str(exc)) from None
        move = quintic_move(self.timeline.angle_at(now), target, self.limits)
        self.timeline.append(now, move)
        self._moving_until, self._running = now + move.duration_s, (0.0, 0.0)
        return move.duration_s

    def run_profile(self, now: float, profile: Trajectory) -> float:
        """Moves to the profile's first position, then runs it; returns the total duration."""
        self._refuse_in_fault()
        problems = self.limits.violations(profile)
        if problems:
            kind = "rate" if problems[0].startswith("peak rate") else \
                "acc" if problems[0].startswith("peak acceleration") else "range"
            raise Rejected(kind, "; ".join(problems))
        start = tuple(float(a) for a in profile.evaluate(np.zeros(1)).angle[0])
        here = self.timeline.angle_at(now)
        begin = now
        if np.max(np.abs(np.subtract(start, here))) > 1e-9:  # not there yet: move first
            move = quintic_move(here, start, self.limits)
            self.timeline.append(now, move)
            begin += move.duration_s
        self.timeline.append(begin, profile)
        self._moving_until, self._running = begin, (begin, begin + profile.duration_s)
        return begin - now + profile.duration_s

    def stop(self, now: float) -> None:
        self.timeline.append(now, Hold(self.timeline.angle_at(now)))
        self._moving_until, self._running = 0.0, (0.0, 0.0)

    def inject_fault(self, now: float, code: str) -> None:
        self.stop(now)
        self.fault = code

    def clear_fault(self) -> None:
        self.fault = None

    def _refuse_in_fault(self) -> None:
        if self.fault is not None:
            raise Rejected("fault", f"fault {self.fault} active")


class EmulatedRig:
    """The stand and triad every emulator of one process shares, on one simulated clock."""

    def __init__(self, config: SimulationConfig, rng: np.random.Generator, *, limits: StandLimits = DEFAULT_LIMITS,
                 clock: SimClock | None = None):
        self.timeline = StandTimeline()
        self.stand = EmulatedStand(self.timeline, limits)
        self.virtual = VirtualRig(replace(config, trajectory=self.timeline), rng)
        self.config = config
        self.clock = clock or SimClock()


class EmulatorHost:
    """Polls every emulator of a rig from one thread, each tick at the rig's simulated now.

    One thread keeps the emulators consistent with each other: a command changes the
    stand's motion from `now` on, and every stream has been written up to `now`.
    """

    def __init__(self, rig: EmulatedRig, emulators: list, tick_s: float = 0.005):
        self.rig, self.emulators, self.tick_s = rig, list(emulators), tick_s
        self.error: Exception | None = None
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self.serve, name="emulator host", daemon=True)

    def start(self) -> "EmulatorHost":
        self._thread.start()
        return self

    def serve(self) -> None:
        """The polling loop; returns when close() is called (or on a defect, kept in .error)."""
        try:
            while not self._stopping.wait(self.tick_s):
                now = self.rig.clock.now()
                for emulator in self.emulators:
                    emulator.poll(now)
        except Exception as exc:  # noqa: BLE001 - surfaced by close()
            log.exception("emulator failed")
            self.error = exc

    def close(self) -> None:
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        for emulator in self.emulators:
            emulator.close()
        if self.error is not None:
            raise RuntimeError(f"the emulator failed: {self.error!r}") from self.error

    def __enter__(self) -> "EmulatorHost":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
