"""The device API: Qt-free interfaces that device plugins implement and the app drives.

Three kinds of device: the two-axis stand, the accelerometer module (ADC stream) and
the level input of the extra step. Drivers know nothing of Qt; their transport
(a pyserial URL, a python-can bus) is injected, and a clock is injected for time
stamps, so that tests run on a manual clock and simulated devices can run instantly.

Angles are in rad and times in s throughout, as in the estimator.

This module is the public API of a device plugin: the device classes to implement, the
blocks their streams deliver, the errors they raise, the clocks and the DeviceContext a
factory receives, and the factory and settings types the registry takes. What the
methods promise is what `triadcal.plugins.testing` checks.
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Literal, Protocol

import numpy as np

from triadcal.estimator.errors import InputError
from triadcal.estimator.limits import StandLimits as StandLimits  # re-exported: part of the device API
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.trajectory import Trajectory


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


class SettingsError(InputError):
    """A setting the device does not take; the message names it and the ones it takes."""


DeviceKindName = Literal["stand", "module", "level"]

# A device's settings by name. The dict a plugin registers holds the defaults and is the
# schema: the app's forms and profiles override them by name, and any other name is a
# SettingsError. Profiles and recordings store settings as JSON, so values are JSON values.
Settings = dict[str, Any]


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
    kind: DeviceKindName
    plugin: str
    model: str = ""
    serial_number: str = ""
    firmware: str = ""


@dataclass(frozen=True)
class AngleBlock:
    """Angle readings that arrived since the last read: t (n,) in s on the host's time base,
    angles (n, 2) in rad; `lost` counts samples missing before this block (sequence gaps).
    A device with a clock of its own also gives each reading's raw stamp on that clock and
    its host receive time (None: the device stamps on the host's time base)."""

    t_s: np.ndarray
    angles_rad: np.ndarray
    lost: int = 0
    t_device_s: np.ndarray | None = None
    t_received_s: np.ndarray | None = None

    @classmethod
    def empty(cls) -> AngleBlock:
        return cls(np.empty(0), np.empty((0, 2)))


@dataclass(frozen=True)
class OutputBlock:
    """Accelerometer outputs that arrived since the last read: t (n,), outputs (n, 3), or
    (n, 3 k) from a module serving k triads (AccelerometerModule.fixture); the raw device
    stamps and receive times as in AngleBlock; the module's temperature in deg C at each
    sample (n,) where it reports one (the run's optional temp_C), else None; an IMU's gyro
    at each sample (n, 3) in deg/s, converted by the module from its message's unit (the
    run's gx_..gz_ columns with the nominal 1 per deg/s, bias 0), else None."""

    t_s: np.ndarray
    outputs: np.ndarray
    unit: str = "mV"
    lost: int = 0
    t_device_s: np.ndarray | None = None
    t_received_s: np.ndarray | None = None
    temp_C: np.ndarray | None = None
    gyro_dps: np.ndarray | None = None

    @classmethod
    def empty(cls, unit: str = "mV", columns: int = 3) -> OutputBlock:
        return cls(np.empty(0), np.empty((0, columns)), unit)


def on_every_sample(values: np.ndarray) -> np.ndarray | None:
    """A block's optional readings (OutputBlock.temp_C, gyro_dps), or None unless every sample has
    one (NaN marks a sample without)."""
    return values if len(values) and np.isfinite(values).all() else None


class StandState(Enum):
    IDLE = "idle"
    MOVING = "moving"
    RUNNING = "running"  # executing a trajectory
    FAULT = "fault"


@dataclass(frozen=True)
class StandStatus:
    state: StandState
    angles_rad: tuple[float, float]
    fault: str | None = None


class Stand(ABC):
    """A two-axis rotary stand. It runs a whole trajectory itself (a HarmonicLaw or a
    StaticPlan of estimator.trajectory) and streams its angle readings meanwhile.

    `limits` is valid after open(). Readings are stamped on the DeviceContext's clock,
    in increasing order. When the link is lost, read_angles() raises DeviceDisconnected
    (or DeviceTimeout for a device that fell silent), once every reading before it has
    been returned."""

    info: DeviceInfo
    limits: StandLimits
    warnings: tuple[str, ...] = ()  # see device_warnings

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def close(self) -> None:
        """Release the link; safe to call twice and after the link was lost."""

    @abstractmethod
    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        """Start a move; raises LimitError for a target outside the limits."""

    @abstractmethod
    def run_trajectory(self, trajectory: Trajectory) -> None:
        """Start a trajectory from its first position; raises LimitError if the stand cannot run it."""

    @abstractmethod
    def stop(self) -> None:
        """Stop all motion now: the stand is at rest within the time its plugin states.
        Must be safe to call at any time, also after a fault."""

    @abstractmethod
    def status(self) -> StandStatus: ...

    @abstractmethod
    def read_angles(self) -> AngleBlock:
        """Readings that arrived since the last call; never blocks for long."""


class AccelerometerModule(ABC):
    """The triad's ADC stream.

    `sample_rate_hz` is valid after open(). Samples flow between start() and stop() (and
    again after the next start()), stamped on the DeviceContext's clock at 1 /
    sample_rate_hz apart, in increasing order; `lost` counts the ones that never arrived.
    When the link is lost, read_outputs() raises DeviceDisconnected (or DeviceTimeout for
    a module that fell silent), once every sample before it has been returned."""

    info: DeviceInfo
    sample_rate_hz: float
    unit: str  # "mV" or "counts"
    warnings: tuple[str, ...] = ()  # see device_warnings
    # Outputs per g (zero offset 0) where the device states its scale, as a flight controller's
    # IMU message does; None: the session's nominal (the device profile's) applies.
    nominal_per_g: float | None = None
    # A device that samples several triads at once (one ADC, one clock): their serials and
    # nominal lever arms, triad k in the outputs' columns 3k..3k+2; None: one triad, 3 columns.
    fixture: Fixture | None = None

    @property
    def output_columns(self) -> int:
        return 3 * (len(self.fixture) if self.fixture is not None else 1)

    @abstractmethod
    def open(self) -> None: ...

    @abstractmethod
    def close(self) -> None:
        """Release the link; safe to call twice and after the link was lost."""

    @abstractmethod
    def start(self) -> None: ...

    @abstractmethod
    def stop(self) -> None:
        """End the stream: reads after it return what arrived before, then nothing."""

    @abstractmethod
    def read_outputs(self) -> OutputBlock:
        """Samples that arrived since the last call; never blocks for long."""


class LevelInput(ABC):
    """The extra step's level or quadrant: one reading of dpsi - dlambda2 with its sigma."""

    info: DeviceInfo
    warnings: tuple[str, ...] = ()  # see device_warnings

    @abstractmethod
    def read_level(self) -> LevelCheck: ...


def device_warnings(*devices: object) -> list[str]:
    """What opened devices want the user told, one line each, though the session can go on (a rate
    the device would not set, and what it runs at instead): each device's `warnings`, set by open().
    A device without the attribute, or None (no level device), has none."""
    return [line for device in devices if device is not None for line in getattr(device, "warnings", ())]


@dataclass
class DeviceContext:
    """What the application hands a device factory: the shared time base, a random
    generator for simulated devices, whether simulated devices run instantly, and whether
    the devices stamp on one clock (a sync line in a lab, emulators of one process on one
    simulated clock): then one time sync maps them all, else each device gets its own."""

    clock: Clock = field(default_factory=MonotonicClock)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng())
    instant: bool = False
    one_device_clock: bool = False
    shared: dict[str, Any] = field(default_factory=dict)  # e.g. one virtual rig for the simulated stand and module


Device = Stand | AccelerometerModule | LevelInput
# What a plugin registers: factory(settings, context) builds the device. `settings` holds
# the registered defaults with the caller's overrides; `context` is the session's.
StandFactory = Callable[[Settings, DeviceContext], Stand]
ModuleFactory = Callable[[Settings, DeviceContext], AccelerometerModule]
LevelFactory = Callable[[Settings, DeviceContext], LevelInput]
