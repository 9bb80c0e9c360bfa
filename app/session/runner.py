"""The procedure runner: one calibration run from the first move to the last sample. Qt-free.

    runner = ProcedureRunner(stand, module, trajectory, clock=context.clock,
                             recorder=Recorder(run_dir, meta=RunMeta(...), settings=..., plugins=plugins.versions()),
                             level=level_device,        # or level_check=LevelCheck(...), or neither
                             abort=threading.Event())
    runner.subscribe(on_chunk)                          # called with each app.acquisition.stream.Chunk
    outcome = runner.run()                              # blocks until done: call it from a worker thread
    outcome.status is a RunStatus (COMPLETE, ABORTED, FAULT); outcome.message says what happened

The caller opens and closes the devices (they belong to the session, not to one run).
`run()` then:
1. reads the level (if a LevelInput was given) and starts the recording (header first);
2. checks the trajectory against `stand.limits` (LimitError before anything moves);
3. moves the stand to the trajectory's first position and waits until it is idle;
4. starts the module, notes t0 = clock.now() in the recording and starts the trajectory;
5. polls both devices every `poll_interval_s`: raw blocks go to the recorder, aligned
   chunks (angles interpolated to the sample times, run time t - t0) to the subscribers;
   the stand's status is polled every `status_interval_s`;
6. ends when the stand reports idle at the trajectory's end; stops the module.

On any fault (DeviceError and its kinds: DeviceTimeout, DeviceDisconnected,
ProtocolError, LimitError; a stand status FAULT; no data for `data_timeout_s`; an
unexpected exception) or when `abort` is set, the stand is commanded to stop, the
module is stopped, the recording is kept, finished and marked incomplete, and run()
returns an outcome whose message names the device and the problem. run() never
raises: an exception in a subscriber is a fault too, reported the same way.

Pacing: with a ManualClock the devices move the clock as they are read (the simulated
devices' instant mode), so the runner never sleeps; with any other clock it sleeps
`poll_interval_s` between polls (override with `sleep`).
"""
from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import numpy as np

from triadcal.app.acquisition.stream import AcquisitionStream, Chunk
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.trajectory import Trajectory
from triadcal.plugins.api import (
    AccelerometerModule,
    Clock,
    DeviceError,
    DeviceTimeout,
    LevelInput,
    LimitError,
    ManualClock,
    Stand,
    StandState,
)

from .job_listener import JobAborted


class RunStatus(StrEnum):
    """How a run ended; the value is what the recording's footer says."""

    COMPLETE = "complete"
    ABORTED = "aborted"
    FAULT = "fault"


@dataclass(frozen=True)
class RunOutcome:
    status: RunStatus
    message: str
    samples: int = 0  # aligned samples handed to the subscribers
    duration_s: float = 0.0  # run time covered by them
    lost_angles: int = 0
    lost_outputs: int = 0
    recording: Path | None = None
    error: Exception | None = None

    @property
    def complete(self) -> bool:
        return self.status == RunStatus.COMPLETE


def _near(angles_rad, target_rad, tolerance_rad: float = math.radians(0.05)) -> bool:
    """Within tolerance on both axes, angles compared modulo a turn."""
    wrapped = (np.subtract(angles_rad, target_rad) + math.pi) % (2 * math.pi) - math.pi
    return bool(np.all(np.abs(wrapped) <= tolerance_rad))


def describe_trajectory(trajectory: Trajectory) -> dict:
    """A JSON-ready description of a trajectory, for the recording's header."""
    doc = {"type": type(trajectory).__name__, "duration_s": float(trajectory.duration_s)}
    if dataclasses.is_dataclass(trajectory):
        for f in dataclasses.fields(trajectory):
            value = getattr(trajectory, f.name)
            if isinstance(value, (int, float, str, tuple, list)):
                doc[f.name] = value
    return doc


class ProcedureRunner:
    def __init__(self, stand: Stand, module: AccelerometerModule, trajectory: Trajectory, *, clock: Clock,
                 recorder=None, level: LevelInput | None = None, level_check: LevelCheck | None = None,
                 abort: threading.Event | None = None, poll_interval_s: float = 0.02,
                 status_interval_s: float = 0.2, data_timeout_s: float = 2.0, move_timeout_s: float | None = None,
                 sleep: Callable[[float], None] | None = None):
        self.stand, self.module, self.trajectory = stand, module, trajectory
        self.clock = clock
        self.recorder = recorder
        self.level, self.level_check = level, level_check
        self.abort = abort or threading.Event()
        self.poll_interval_s = poll_interval_s
        self.status_interval_s = status_interval_s
        self.data_timeout_s = data_timeout_s
        self.move_timeout_s = move_timeout_s
        if sleep is None:
            sleep = (lambda seconds: None) if isinstance(clock, ManualClock) else time.sleep
        self._sleep = sleep
        self._subscribers: list[Callable[[Chunk], None]] = []
        self.stream: AcquisitionStream | None = None  # the current run's

    def subscribe(self, on_chunk: Callable[[Chunk], None]) -> None:
        self._subscribers.append(on_chunk)

    # -- the procedure -----------------------------------------------------------------

    def run(self) -> RunOutcome:
        status, message, error = RunStatus.COMPLETE, "", None
        try:
            level = self.level.read_level() if self.level is not None else self.level_check
            if self.recorder is not None:
                self.recorder.start(devices={"stand": self.stand.info, "module": self.module.info,
                                             **({"level": self.level.info} if self.level is not None else {})},
                                    trajectory=describe_trajectory(self.trajectory), level=level)
            problems = self.stand.limits.violations(self.trajectory)
            if problems:
                raise LimitError("the trajectory exceeds the stand's limits: " + "; ".join(problems))
            self._move_to_start()
            self._run_trajectory()
            message = f"run complete: {self.trajectory.duration_s:.1f} s trajectory"
        except JobAborted:
            status, message = RunStatus.ABORTED, "aborted by the operator"
        except DeviceError as exc:
            status, message, error = RunStatus.FAULT, str(exc), exc
        except Exception as exc:  # a fault is reported, never raised into the GUI's worker
            status, message, error = RunStatus.FAULT, f"unexpected error: {type(exc).__name__}: {exc}", exc
        if status != RunStatus.COMPLETE:
            message += self._stop_everything()
        else:
            message += self._stop_module()
        return self._finish(status, message, error)

    def _move_to_start(self) -> None:
        start = self.trajectory.evaluate(np.array([0.0])).angle[0]
        here = self._stand_status().angles_rad  # a stand still in fault from before stops the run here
        distance = float(np.max(np.abs(np.subtract(start, here))))
        timeout = self.move_timeout_s or 10.0 + 3.0 * distance / self.stand.limits.peak_rate_rad_s
        self.stand.move_to(float(start[0]), float(start[1]))
        deadline = self.clock.now() + timeout
        next_status = -math.inf
        seen_moving = False
        while True:
            self._check_abort()
            self.module.read_outputs()  # drained: nothing before the trajectory is recorded
            self.stand.read_angles()
            now = self.clock.now()
            if now >= next_status:
                next_status = now + self.status_interval_s
                status = self._stand_status()
                seen_moving |= status.state == StandState.MOVING
                # Idle before the move shows up is not arrival: it must have moved, or be there.
                if status.state == StandState.IDLE and (seen_moving or _near(status.angles_rad, start)):
                    return
            if now > deadline:
                raise DeviceTimeout(f"stand: did not reach the start position "
                                    f"({math.degrees(start[0]):.2f}, {math.degrees(start[1]):.2f}) deg "
                                    f"within {timeout:.1f} s")
            self._sleep(self.poll_interval_s)

    def _run_trajectory(self) -> None:
        self.module.start()
        self.module.read_outputs()  # samples from before t0 are dropped
        readings_before = self.stand.read_angles()
        t0 = self.clock.now()
        duration = self.trajectory.duration_s
        stream = self.stream = AcquisitionStream(t0, end_s=duration, unit=self.module.unit,
                                                 columns=self.module.output_columns)
        for callback in self._subscribers:
            stream.subscribe(callback)
        if self.recorder is not None:
            self.recorder.trajectory_started(t0)
        self._take_angles(readings_before)  # they bracket the first samples after t0
        self.stand.run_trajectory(self.trajectory)
        last_angles = last_outputs = t0
        next_status = t0 + self.status_interval_s
        seen_running = False
        tolerance = max(1.0, 0.01 * duration)
        while True:
            self._check_abort()
            # The module first: an instant simulation's clock moves on its read, and the
            # readings up to the same moment then pair at once.
            outputs = self.module.read_outputs()
            self._take_outputs(outputs)
            angles = self.stand.read_angles()
            self._take_angles(angles)
            now = self.clock.now()
            if len(angles.t_s):
                last_angles = now
            if len(outputs.t_s):
                last_outputs = now
            for name, last in (("stand: no angle readings", last_angles), ("module: no samples", last_outputs)):
                if now - last > self.data_timeout_s:
                    raise DeviceTimeout(f"{name} for {now - last:.1f} s (timeout {self.data_timeout_s:g} s)")
            if now >= next_status:
                next_status = now + self.status_interval_s
                state = self._stand_status().state
                seen_running |= state == StandState.RUNNING
                if state == StandState.IDLE and (seen_running or now - t0 > tolerance):
                    if now - t0 < duration - tolerance:
                        raise DeviceError(f"stand: stopped at t = {now - t0:.1f} s, before the trajectory's "
                                          f"end at {duration:.1f} s")
                    break
            if now - t0 > duration + tolerance + self.data_timeout_s:
                raise DeviceTimeout(f"stand: still running {now - t0 - duration:.1f} s after the trajectory's end")
            self._sleep(self.poll_interval_s)
        self._take_outputs(self.module.read_outputs())  # the tail up to the end
        self._take_angles(self.stand.read_angles())

    # -- helpers -----------------------------------------------------------------------

    def _take_outputs(self, block) -> None:
        if self.recorder is not None:
            self.recorder.write_outputs(block)
        self.stream.feed_outputs(block)

    def _take_angles(self, block) -> None:
        if self.recorder is not None:
            self.recorder.write_angles(block)
        self.stream.feed_angles(block)

    def _stand_status(self):
        status = self.stand.status()
        if status.state == StandState.FAULT:
            raise DeviceError(f"stand fault: {status.fault or 'no reason given'}")
        return status

    def _check_abort(self) -> None:
        if self.abort.is_set():
            raise JobAborted()

    def _stop_everything(self) -> str:
        """Command the stand to stop, whatever state the link is in; report what failed."""
        notes = ""
        try:
            self.stand.stop()
        except Exception as exc:
            notes += f"; the stop command to the stand failed too ({type(exc).__name__}: {exc})"
        return notes + self._stop_module()

    def _stop_module(self) -> str:
        try:
            self.module.stop()
        except Exception as exc:
            return f"; stopping the module failed ({type(exc).__name__}: {exc})"
        return ""

    def _finish(self, status: RunStatus, message: str, error: Exception | None) -> RunOutcome:
        totals = self.stream.finish() if self.stream is not None else None
        samples = totals.samples if totals else 0
        duration = self.stream.last_t_s if self.stream is not None and samples else 0.0
        path = None
        if self.recorder is not None:
            try:
                path = self.recorder.finish(status=status, message=message, totals=totals)
            except Exception as exc:
                message += f"; the recording could not be finished ({type(exc).__name__}: {exc})"
                status = RunStatus.FAULT if status == RunStatus.COMPLETE else status
        return RunOutcome(status, message, samples, duration, totals.lost_angles if totals else 0,
                          totals.lost_outputs if totals else 0, path, error)
