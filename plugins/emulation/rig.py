"""The emulated rig: one simulated stand (its firmware's motion planner) and the triad on
its platter, shared by the wire-protocol emulators so the module sees the motion the
stand executes. Physics comes from estimator.simulate.VirtualRig; time is simulated,
at real-time pace or faster (time_scale), never read from anywhere else.
"""
from __future__ import annotations

import logging
import threading
import time
from dataclasses import replace

import numpy as np

from triadcal.estimator.model import DEG
from triadcal.estimator.simulate import SimulationConfig, VirtualRig
from triadcal.estimator.trajectory import Trajectory
from triadcal.plugins.api import LimitError, StandLimits, StandState
from triadcal.plugins.kinematics import StandTimeline

log = logging.getLogger(__name__)

DEFAULT_LIMITS = StandLimits(peak_rate_rad_s=90 * DEG, peak_acc_rad_s2=120 * DEG)
# Simulated seconds a stream catches up at most after a stall of the polling thread; older
# samples are skipped (the sequence gap shows them as lost). Generous: a loaded test machine
# at 25x real time stalls for 0.1 s now and then.
MAX_BACKLOG_S = 30.0


def due_samples(next_index: int, t0_s: float, rate_hz: float, now: float):
    """(indices, times) of a stream's samples k >= next_index at t0_s + k / rate_hz that are
    due by `now`, skipping what lies more than MAX_BACKLOG_S behind; both empty if none is due."""
    last = int(np.floor((now - t0_s) * rate_hz))
    k = np.arange(max(next_index, last - int(MAX_BACKLOG_S * rate_hz)), last + 1)
    return k, t0_s + k / rate_hz


class SimClock:
    """Simulated seconds since creation: the monotonic wall clock times time_scale."""

    def __init__(self, time_scale: float = 1.0, wall=time.monotonic):
        if time_scale <= 0:
            raise ValueError(f"time_scale must be positive, got {time_scale}")
        self.time_scale, self._wall = time_scale, wall
        self._start = wall()

    def now(self) -> float:
        return (self._wall() - self._start) * self.time_scale


class Rejected(Exception):
    """A command the emulated stand refuses; `kind` is range, rate, acc or fault."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


class EmulatedStand:
    """The stand's firmware: checks commands against its limits and plans the motion on
    the rig's timeline, with the simulated stand's planner (plugins.kinematics)."""

    def __init__(self, timeline: StandTimeline, limits: StandLimits = DEFAULT_LIMITS):
        self.timeline, self.limits = timeline, limits
        self.fault: str | None = None  # the protocol's fault code, latched until cleared

    def state(self, now: float) -> StandState:
        if self.fault is not None:
            return StandState.FAULT
        return self.timeline.state(now)

    def move_to(self, now: float, target) -> float:
        """Starts a move; returns its duration."""
        self._refuse_in_fault()
        try:
            return self.timeline.move_to(now, target, self.limits) - now
        except LimitError as exc:
            raise Rejected("range", str(exc)) from None

    def run_trajectory(self, now: float, trajectory: Trajectory) -> float:
        """Moves to the trajectory's first position, then runs it; returns the total duration."""
        self._refuse_in_fault()
        problems = self.limits.violations(trajectory)
        if problems:
            kind = "rate" if problems[0].startswith("peak rate") else \
                "acc" if problems[0].startswith("peak acceleration") else "range"
            raise Rejected(kind, "; ".join(problems))
        return self.timeline.start_trajectory(now, trajectory, self.limits) - now

    def stop(self, now: float) -> None:
        self.timeline.stop(now)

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
        self.timeline = StandTimeline(0.0)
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

    def start(self) -> EmulatorHost:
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

    def __enter__(self) -> EmulatorHost:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
