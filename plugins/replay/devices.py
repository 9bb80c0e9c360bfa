"""Replay: a recorded run (the run format of METHOD.md) played back as if live.

The replay stand streams the recorded angle readings and the replay module the
recorded outputs, both re-timed from the moment the stand starts its trajectory; the
trajectory itself is the recording (`ReplayStand.recorded_trajectory()` gives it to the
runner, whose checks and end detection then work as with a real stand). Moves are
accepted and take no time: a replay cannot be anywhere but where the recording was.
Pacing, real time or instant, is plugins.pacing's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from triadcal.estimator.model import LevelCheck
from triadcal.estimator.runfile import RunData, read_run
from triadcal.estimator.trajectory import Motion
from triadcal.plugins.api import (
    AccelerometerModule,
    AngleBlock,
    DeviceContext,
    DeviceError,
    DeviceInfo,
    LevelInput,
    OutputBlock,
    Stand,
    StandLimits,
    StandState,
    StandStatus,
)
from triadcal.plugins.pacing import Pacer
from triadcal.plugins.settings import Setting, SettingsSchema

PLUGIN = "replay"
SETTINGS = SettingsSchema.of(
    Setting("path", "", "the run file to play (run.csv, with its run.json beside it)", "file", label="Run file"),
    Setting("chunk_s", 0.1, "instant mode: simulated seconds each read brings", unit="s", minimum=0.001,
            maximum=60.0, label="Instant-mode chunk"))


@dataclass(frozen=True)
class RecordedMotion:
    """The recorded angle readings as a trajectory (derivatives by finite differences)."""

    t_s: np.ndarray
    angles_rad: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    def evaluate(self, t) -> Motion:
        t = np.atleast_1d(np.asarray(t, float))
        angle = np.stack([np.interp(t, self.t_s, self.angles_rad[:, k]) for k in range(2)], axis=-1)
        rate_at = np.gradient(self.angles_rad, self.t_s, axis=0)
        acc_at = np.gradient(rate_at, self.t_s, axis=0)
        rate = np.stack([np.interp(t, self.t_s, rate_at[:, k]) for k in range(2)], axis=-1)
        acc = np.stack([np.interp(t, self.t_s, acc_at[:, k]) for k in range(2)], axis=-1)
        return Motion(t, angle, rate, acc)


class ReplaySession:
    """The run being replayed and where the replay is in it; shared by the stand and module."""

    def __init__(self, settings: dict, context: DeviceContext):
        path = Path(settings["path"])
        if not settings["path"]:
            raise ValueError("replay: setting 'path' must name a run file (run.csv with its run.json)")
        run = read_run(path)  # a bad file raises RunFileError, which names the file and the defect
        if run.angles_rad is None:
            raise ValueError(f"replay: {path.name} has no angle readings; a replay needs a stand run")
        self.path = path
        self.run = RunData(run.t - run.t[0], run.angles_rad, run.outputs, run.meta)
        self.pacer = Pacer(context, settings["chunk_s"], "replay devices")
        self.context = context
        self.origin_s: float | None = None  # host time of the recording's t = 0

    @classmethod
    def shared(cls, settings: dict, context: DeviceContext) -> ReplaySession:
        key = f"replay.session:{Path(settings['path']).resolve()}"
        if key not in context.shared:
            context.shared[key] = cls(settings, context)
        return context.shared[key]

    def start(self) -> None:
        if self.origin_s is None:
            self.origin_s = self.context.clock.now()

    def due(self, after_s: float, until_s: float) -> np.ndarray:
        """Indices of the samples whose host time lies in (after_s, until_s]."""
        if self.origin_s is None:
            return np.empty(0, int)
        host = self.run.t + self.origin_s
        return np.arange(np.searchsorted(host, after_s, side="right"), np.searchsorted(host, until_s, side="right"))

    def finished(self, now: float) -> bool:
        return self.origin_s is not None and now - self.origin_s >= self.run.duration_s


class ReplayStand(Stand):
    def __init__(self, settings: dict, context: DeviceContext):
        self.session = ReplaySession.shared(settings, context)
        self.info = DeviceInfo("stand", PLUGIN, model=f"replay of {self.session.path.name}")
        self.limits = StandLimits(math.inf, math.inf)
        self._last = -math.inf
        self._stopped = False

    def recorded_trajectory(self) -> RecordedMotion:
        return RecordedMotion(self.session.run.t, self.session.run.angles_rad)

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        pass

    def run_trajectory(self, trajectory) -> None:
        if self.session.origin_s is not None:
            raise DeviceError(f"replay: {self.session.path.name} has been played already; create a new replay")
        self.session.start()
        self._stopped = False

    def stop(self) -> None:
        self._stopped = True

    def status(self) -> StandStatus:
        run, now = self.session.run, self.session.context.clock.now()
        if self.session.origin_s is None:
            return StandStatus(StandState.IDLE, tuple(map(float, run.angles_rad[0])))
        k = min(max(int(np.searchsorted(run.t + self.session.origin_s, now)) - 1, 0), run.samples - 1)
        running = not (self._stopped or self.session.finished(now))
        return StandStatus(StandState.RUNNING if running else StandState.IDLE, tuple(map(float, run.angles_rad[k])))

    def read_angles(self) -> AngleBlock:
        now = self.session.pacer.now("stand")
        if self._stopped or self.session.origin_s is None:
            return AngleBlock.empty()
        k = self.session.due(self._last, now)
        self._last = now
        return AngleBlock(self.session.run.t[k] + self.session.origin_s, self.session.run.angles_rad[k]) \
            if len(k) else AngleBlock.empty()


class ReplayModule(AccelerometerModule):
    def __init__(self, settings: dict, context: DeviceContext):
        self.session = ReplaySession.shared(settings, context)
        self.session.pacer.module_attached = True
        self.info = DeviceInfo("module", PLUGIN, model=f"replay of {self.session.path.name}")
        self.sample_rate_hz = self.session.run.sample_rate_hz
        self.unit = self.session.run.meta.output_unit
        self._last = -math.inf
        self._running = False

    def open(self) -> None:
        pass

    def close(self) -> None:
        self._running = False

    def start(self) -> None:
        self._running = True

    def stop(self) -> None:
        self._running = False

    def read_outputs(self) -> OutputBlock:
        now = self.session.pacer.now("module")
        if not self._running or self.session.origin_s is None:
            return OutputBlock.empty(self.unit)
        k = self.session.due(self._last, now)
        self._last = now
        if not len(k):
            return OutputBlock.empty(self.unit)
        return OutputBlock(self.session.run.t[k] + self.session.origin_s, self.session.run.outputs[k], self.unit)


class ReplayLevel(LevelInput):
    """The level reading stored with the run."""

    def __init__(self, settings: dict, context: DeviceContext):
        self.session = ReplaySession.shared(settings, context)
        self.info = DeviceInfo("level", PLUGIN, model=f"replay of {self.session.path.name}")

    def read_level(self) -> LevelCheck:
        level = self.session.run.meta.level_check
        if level is None:
            raise DeviceError(f"replay: {self.session.path.name} holds no level reading")
        return level
