"""The device API: Qt-free interfaces that device plugins implement and the app drives.

Three kinds of device: the two-axis stand, the accelerometer module (ADC stream) and
the level input of the extra step. Drivers know nothing of Qt; their transport
(a pyserial URL, a python-can bus) is injected, and a clock is injected for time
stamps, so that tests run on a manual clock and simulated devices can run instantly.

Angles are in rad and times in s throughout, as in the estimator.
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

import numpy as np

from triadcal.estimator.runfile import LevelCheck
from triadcal.estimator.trajectory import Trajectory, peak_rate_and_acceleration


class DeviceError(Exception):
    """A device problem; the message names the device and what went wrong."""


class DeviceTimeout(DeviceError):
    """The device stopped answering within its timeout."""


class DeviceDisconnected(DeviceError):
    """The link to the device is gone."""


class ProtocolError(DeviceError):
    """A frame or line that does not parse: bad sync, bad checksum or CRC, bad field."""


class LimitError(DeviceError):
    """A command outside the stand's limits (angle range, peak rate, peak acceleration)."""


class Clock(Protocol):
    def now(self) -> float: ...


class MonotonicClock:
    """The host's monotonic clock: the one time base of a live acquisition."""

    def now(self) -> float:
        return time.monotonic()


class ManualClock:
    """A clock that moves only when told: for tests and instant simulation."""

    def __init__(self, start: float = 0.0):
        self._now = float(start)

    def now(self) -> float:
        return self._now

    def advance(self, seconds: float) -> None:
        self._now += seconds


@dataclass(frozen=True)
class DeviceInfo:
    kind: str  # "stand", "module" or "level"
    plugin: str
    model: str = ""
    serial_number: str = ""
    firmware: str = ""


@dataclass(frozen=True)
class StandLimits:
    """What the stand can do; the planner and the wizard check profiles against it."""

    peak_rate_rad_s: float
    peak_acc_rad_s2: float
    lambda1_range_rad: tuple[float, float] | None = None  # None: unlimited rotation
    lambda2_range_rad: tuple[float, float] | None = None

    def violations(self, trajectory: Trajectory) -> list[str]:
        """Human-readable reasons why the stand cannot run this motion; empty if it can."""
        problems = []
        rate, acc = peak_rate_and_acceleration(trajectory)
        if rate > self.peak_rate_rad_s * (1 + 1e-9):
            problems.append(f"peak rate {np.degrees(rate):.1f} deg/s exceeds the stand's "
                            f"{np.degrees(self.peak_rate_rad_s):.1f} deg/s")
        if acc > self.peak_acc_rad_s2 * (1 + 1e-9):
            problems.append(f"peak acceleration {np.degrees(acc):.1f} deg/s^2 exceeds the stand's "
                            f"{np.degrees(self.peak_acc_rad_s2):.1f} deg/s^2")
        t = np.arange(0.0, trajectory.duration_s, 0.01)
        angles = trajectory.evaluate(t).angle
        for axis, span in enumerate((self.lambda1_range_rad, self.lambda2_range_rad)):
            if span is not None:
                lo, hi = angles[:, axis].min(), angles[:, axis].max()
                if lo < span[0] - 1e-9 or hi > span[1] + 1e-9:
                    problems.append(f"lambda{axis + 1} spans {np.degrees(lo):.1f}..{np.degrees(hi):.1f} deg, "
                                    f"outside the stand's {np.degrees(span[0]):.1f}..{np.degrees(span[1]):.1f} deg")
        return problems

    def check_position(self, lambda1: float, lambda2: float) -> None:
        for axis, (value, span) in enumerate(((lambda1, self.lambda1_range_rad), (lambda2, self.lambda2_range_rad))):
            if span is not None and not span[0] <= value <= span[1]:
                raise LimitError(f"lambda{axis + 1} = {np.degrees(value):.3f} deg is outside the stand's range "
                                 f"{np.degrees(span[0]):.1f}..{np.degrees(span[1]):.1f} deg")


@dataclass(frozen=True)
class AngleBlock:
    """Angle readings that arrived since the last read: t (n,) in s on the host's time base,
    angles (n, 2) in rad; `lost` counts samples missing before this block (sequence gaps)."""

    t_s: np.ndarray
    angles_rad: np.ndarray
    lost: int = 0

    @classmethod
    def empty(cls) -> "AngleBlock":
        return cls(np.empty(0), np.empty((0, 2)))


@dataclass(frozen=True)
class OutputBlock:
    """Accelerometer outputs that arrived since the last read: t (n,), outputs (n, 3)."""

    t_s: np.ndarray
    outputs: np.ndarray
    unit: str = "mV"
    lost: int = 0

    @classmethod
    def empty(cls, unit: str = "mV") -> "OutputBlock":
        return cls(np.empty(0), np.empty((0, 3)), unit)


class StandState(Enum):
    IDLE = "idle"
    MOVING = "moving"
    RUNNING = "running"  # executing a profile
    FAULT = "fault"


@dataclass(frozen=True)
class StandStatus:
    state: StandState
    angles_rad: tuple[float, float]
    fault: str | None = None


class Stand(ABC):
    """A two-axis rotary stand. It runs a whole profile itself (a HarmonicLaw or a
    StaticPlan of estimator.trajectory) and streams its angle readings meanwhile."""

    info: DeviceInfo
    limits: StandLimits

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def close(self) -> None: ...

    @abstractmethod
    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        """Start a move; raises LimitError for a target outside the limits."""

    @abstractmethod
    def run_profile(self, profile: Trajectory) -> None:
        """Start a profile from its first position; raises LimitError if the stand cannot run it."""

    @abstractmethod
    def stop(self) -> None:
        """Stop all motion now. Must be safe to call at any time, also after a fault."""

    @abstractmethod
    def status(self) -> StandStatus: ...

    @abstractmethod
    def read_angles(self) -> AngleBlock:
        """Readings that arrived since the last call; never blocks for long."""


class AccelerometerModule(ABC):
    """The triad's ADC stream."""

    info: DeviceInfo
    sample_rate_hz: float
    unit: str  # "mV" or "counts"

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def close(self) -> None: ...

    @abstractmethod
    def start(self) -> None: ...

    @abstractmethod
    def stop(self) -> None: ...

    @abstractmethod
    def read_outputs(self) -> OutputBlock:
        """Samples that arrived since the last call; never blocks for long."""


class LevelInput(ABC):
    """The extra step's level or quadrant: one reading of dpsi - dlambda2 with its sigma."""

    info: DeviceInfo

    @abstractmethod
    def read_level(self) -> LevelCheck: ...


@dataclass
class DeviceContext:
    """What the application hands a device factory: the shared time base, a random
    generator for simulated devices, and whether simulated devices run instantly."""

    clock: Clock = field(default_factory=MonotonicClock)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng())
    instant: bool = False
    shared: dict = field(default_factory=dict)  # e.g. one virtual rig for the simulated stand and module
