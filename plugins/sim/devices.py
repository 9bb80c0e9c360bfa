"""The simulated stand, module and level: one estimator.simulate.VirtualRig behind all three.

The devices share a `SimSession` through DeviceContext.shared, so the module's outputs
follow exactly what the stand was commanded to do. Times are the context clock's.

Pacing (real time, or instant on a ManualClock) is plugins.pacing's.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from triadcal.estimator.model import ARCMIN, LevelCheck, StandErrors
from triadcal.estimator.multi.fixture_file import read_fixture
from triadcal.estimator.multi.simulate import evenly, module_configs
from triadcal.estimator.simulate import PRESETS, SimulationConfig, VirtualRig, preset, with_overrides
from triadcal.estimator.trajectory import Trajectory
from triadcal.plugins.api import (
    AccelerometerModule,
    AngleBlock,
    DeviceContext,
    DeviceDisconnected,
    DeviceError,
    DeviceInfo,
    LevelInput,
    OutputBlock,
    Stand,
    StandLimits,
    StandState,
    StandStatus,
)
from triadcal.plugins.kinematics import StandTimeline
from triadcal.plugins.pacing import Pacer
from triadcal.plugins.settings import Setting, SettingsSchema

PLUGIN = "sim"
SHARED_KEY = "sim.session"

# Settings that define the virtual rig; the stand, module and level must agree on them.
# None keeps the preset's value.
RIG_SETTINGS = SettingsSchema.of(
    Setting("preset", "table4-exp1", "the simulated experiment (estimator.simulate presets)", choices=tuple(PRESETS)),
    Setting("seed", 0, "seed of the truth and the noise; none draws a new rig each session", minimum=0,
            optional=True),
    Setting("config", None, "a SimulationConfig instead of the preset (the virtual lab's; its trajectory is ignored)",
            "object"),
    Setting("sample_rate_hz", None, "the module's sample rate; none: the preset's", "float", unit="Hz",
            minimum=1.0, maximum=100_000.0, optional=True),
    Setting("noise_mg", None, "white noise of each accelerometer; none: the preset's", "float", unit="mg",
            minimum=0.0, maximum=1000.0, optional=True),
    Setting("angle_noise_arcsec", None, "noise of the angle sensors; none: the preset's", "float", unit="arcsec",
            minimum=0.0, maximum=3600.0, optional=True),
    Setting("angle_quantum_arcsec", None, "resolution of the angle sensors; none: the preset's", "float",
            unit="arcsec", minimum=0.0, maximum=3600.0, optional=True, label="Angle resolution"),
    Setting("angle_offset_ms", None, "the angle readings' lag behind the module's stamps (METHOD.md section 9); "
            "none: the preset's", "float", unit="ms", minimum=-1000.0, maximum=1000.0, optional=True,
            label="Angle lag"),
    Setting("clock_drift_ppm", None, "how fast the module's clock runs (METHOD.md section 9); none: the preset's",
            "float", unit="ppm", minimum=-1e5, maximum=1e5, optional=True),
    Setting("level_sigma_arcsec", None, "1-sigma of the level reading; none: the preset's", "float", unit="arcsec",
            minimum=0.0, maximum=36_000.0, optional=True, label="Level 1-sigma"),
    Setting("stand_arcmin", None, "the stand's errors dpsi, dtheta, dlambda1, dlambda2; none: the preset's",
            "floats", unit="arcmin", minimum=-600.0, maximum=600.0, length=4, optional=True, label="Stand errors"),
    Setting("chunk_s", 0.25, "instant mode: simulated seconds each read brings", unit="s", minimum=0.001,
            maximum=60.0, label="Instant-mode chunk"))
STAND_SETTINGS = RIG_SETTINGS.with_settings(
    Setting("angle_rate_hz", 100.0, "telemetry rate of the angle sensors", unit="Hz", minimum=1.0, maximum=10_000.0,
            label="Angle telemetry rate"),
    Setting("peak_rate_deg_s", 100.0, "the stand's peak rate", unit="deg/s", minimum=1.0, maximum=3600.0),
    Setting("peak_acc_deg_s2", 200.0, "the stand's peak acceleration", unit="deg/s2", minimum=1.0, maximum=36_000.0,
            label="Peak acceleration"),
    Setting("lambda1_range_deg", None, "lambda1's travel [low, high]; none: unlimited rotation", "floats",
            unit="deg", length=2, optional=True, label="Lambda1 travel"),
    Setting("lambda2_range_deg", None, "lambda2's travel [low, high]; none: unlimited rotation", "floats",
            unit="deg", length=2, optional=True, label="Lambda2 travel"),
    Setting("fault_at_s", None, "a servo fault this long after a trajectory starts (fault tests); none: never",
            "float", unit="s", minimum=0.0, optional=True, label="Servo fault after"))
MODULE_SETTINGS = RIG_SETTINGS.with_settings(
    Setting("drop_probability", 0.0, "chance that a sample is lost on the link (sequence gaps)", minimum=0.0,
            maximum=1.0),
    Setting("disconnect_at_s", None, "the link drops this long after start() (fault tests); none: never", "float",
            unit="s", minimum=0.0, optional=True, label="Link drop after"),
    Setting("modules", 1, "triads the module samples at once, evenly round the platter (several: a session)",
            minimum=1, maximum=16, label="Triads"),
    Setting("fixture", None, "a fixture file (triadcal-fixture/1) naming the triads and where each sits; "
            "none: `modules` of them", "file", optional=True, label="Fixture file"))
LEVEL_SETTINGS = RIG_SETTINGS


def rig_config(settings: dict, rng: np.random.Generator) -> SimulationConfig:
    """The SimulationConfig the rig settings describe; rng draws any random truth."""
    config = settings["config"] or preset(settings["preset"], rng)
    changes = {k: settings[k] for k in ("sample_rate_hz", "noise_mg", "angle_noise_arcsec",
                                        "angle_quantum_arcsec", "angle_offset_ms", "clock_drift_ppm",
                                        "level_sigma_arcsec")
               if settings[k] is not None}
    if settings["stand_arcmin"] is not None:
        dpsi, dtheta, dl1, dl2 = (float(a) * ARCMIN for a in settings["stand_arcmin"])
        changes["truth"] = replace(config.truth, stand=StandErrors(dpsi, dtheta, dl1, dl2))
    return with_overrides(config, **changes)


class SimSession:
    """The virtual rig, the stand's timeline and the pacing, shared by the simulated devices."""

    def __init__(self, settings: dict, context: DeviceContext):
        self.pacer = Pacer(context, settings["chunk_s"], "simulated devices")
        self.rig_settings = {k: settings[k] for k in RIG_SETTINGS.names()}
        self.context = context
        # Separate streams for the truth, the rig's noise and the link's losses, so that
        # changing one setting does not reshuffle the others. The truth's stream is the one
        # `preset(name, default_rng(seed))` draws, so a test can rebuild the truth.
        seed = settings["seed"]
        if seed is None:
            truth_rng, noise_rng, self.drop_rng = context.rng.spawn(3)
        else:
            truth_rng = np.random.default_rng(int(seed))
            noise_rng, self.drop_rng = (np.random.default_rng([int(seed), k]) for k in (1, 2))
        base = rig_config(settings, truth_rng)
        start = base.trajectory.evaluate(np.array([0.0])).angle[0]
        self.timeline = StandTimeline(context.clock.now(), start)
        self.config = with_overrides(base, trajectory=self.timeline)
        self.rig = VirtualRig(self.config, noise_rng)

    @classmethod
    def shared(cls, settings: dict, context: DeviceContext) -> SimSession:
        session = context.shared.get(SHARED_KEY)
        if session is None:
            session = context.shared[SHARED_KEY] = cls(settings, context)
        else:
            mine = {k: settings[k] for k in RIG_SETTINGS.names()}
            theirs = session.rig_settings
            # A SimulationConfig holds arrays: the same object or a different rig.
            differ = sorted(k for k in RIG_SETTINGS.names() if mine[k] is not theirs[k]
                            and (k == "config" or mine[k] != theirs[k]))
            if differ:
                raise ValueError("the simulated devices share one rig, but their settings differ in "
                                 + ", ".join(differ))
        return session

    def now(self, reader: str) -> float:
        return self.pacer.now(reader)


def _grid_between(origin: float, rate_hz: float, after: float, until: float) -> np.ndarray:
    """Times origin + k / rate in (after, until]."""
    first = math.floor((after - origin) * rate_hz + 1e-9) + 1
    last = math.floor((until - origin) * rate_hz + 1e-9)
    return origin + np.arange(first, last + 1) / rate_hz


def _range(deg):
    return None if deg is None else (math.radians(deg[0]), math.radians(deg[1]))


class SimStand(Stand):
    def __init__(self, settings: dict, context: DeviceContext):
        self.session = SimSession.shared(settings, context)
        self.info = DeviceInfo("stand", PLUGIN, model="virtual two-axis stand")
        self.limits = StandLimits(math.radians(settings["peak_rate_deg_s"]), math.radians(settings["peak_acc_deg_s2"]),
                                  _range(settings["lambda1_range_deg"]), _range(settings["lambda2_range_deg"]))
        self.angle_rate_hz = float(settings["angle_rate_hz"])
        self.fault_at_s = settings["fault_at_s"]
        self._open = False
        self._origin = self._last = context.clock.now()
        self._trajectory_start = None
        self._fault = None

    def open(self) -> None:
        self._open = True
        self._last = self.session.context.clock.now()

    def close(self) -> None:
        self._open = False

    def _require_open(self):
        if not self._open:
            raise DeviceError("simulated stand: not connected (call open() first)")

    def _check_fault(self, now: float) -> None:
        if (self._fault is None and self.fault_at_s is not None and self._trajectory_start is not None
                and now >= self._trajectory_start + self.fault_at_s):
            self._fault = "simulated servo fault on axis 1"
            self.session.timeline.stop(self._trajectory_start + self.fault_at_s)

    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        self._require_open()
        now = self.session.context.clock.now()
        self.session.timeline.move_to(now, (lambda1_rad, lambda2_rad), self.limits)
        self._trajectory_start = None

    def run_trajectory(self, trajectory: Trajectory) -> None:
        self._require_open()
        now = self.session.context.clock.now()
        first = trajectory.evaluate(np.array([0.0])).angle[0]
        here = self.session.timeline.position(now)
        if np.max(np.abs(np.subtract(first, here))) > 1e-6:
            raise DeviceError(f"simulated stand: the trajectory starts at ({math.degrees(first[0]):.3f}, "
                              f"{math.degrees(first[1]):.3f}) deg but the stand is at ({math.degrees(here[0]):.3f}, "
                              f"{math.degrees(here[1]):.3f}) deg; move there first")
        self.session.timeline.run_trajectory(now, trajectory, self.limits)
        self._trajectory_start = now
        self._fault = None

    def stop(self) -> None:
        now = self.session.context.clock.now()
        self.session.timeline.stop(now)

    def status(self) -> StandStatus:
        now = self.session.context.clock.now()
        self._check_fault(now)
        angles = self.session.timeline.position(now)
        if self._fault is not None:
            return StandStatus(StandState.FAULT, angles, self._fault)
        return StandStatus(self.session.timeline.state(now), angles)

    def read_angles(self) -> AngleBlock:
        self._require_open()
        now = self.session.now("stand")
        t = _grid_between(self._origin, self.angle_rate_hz, self._last, now)
        self._last = now
        if len(t) == 0:
            return AngleBlock.empty()
        return AngleBlock(t, self.session.rig.angle_readings(t))


class SimModule(AccelerometerModule):
    def __init__(self, settings: dict, context: DeviceContext):
        self.session = SimSession.shared(settings, context)
        self.session.pacer.module_attached = True
        self.info = DeviceInfo("module", PLUGIN, model="virtual triad")
        self.sample_rate_hz = float(self.session.config.sample_rate_hz)
        self.unit = "mV"
        self.fixture, self.triad_configs, self._rigs = self._triads(settings)
        self.drop_probability = float(settings["drop_probability"])
        self.disconnect_at_s = settings["disconnect_at_s"]
        self._open = self._running = False
        self._origin = self._last = self._started = context.clock.now()

    def _triads(self, settings: dict):
        """(fixture, each triad's SimulationConfig, each triad's rig) of a module serving several
        triads on the session's stand, each its own random truth (drawn from the seed); (None,
        {}, [the session's rig]) for one."""
        config = self.session.config
        if settings["fixture"] is not None:
            fixture = read_fixture(settings["fixture"])
        elif settings["modules"] > 1:
            fixture = evenly(config, int(settings["modules"]))
        else:
            return None, {}, [self.session.rig]
        seed = self.session.rig_settings["seed"]
        truth_rng = self.session.context.rng.spawn(1)[0] if seed is None else np.random.default_rng([int(seed), 3])
        configs = module_configs(config, fixture, truth_rng)
        noise = truth_rng.spawn(len(configs))
        return fixture, configs, [VirtualRig(c, rng) for c, rng in zip(configs.values(), noise)]

    def open(self) -> None:
        self._open = True

    def close(self) -> None:
        self._open = self._running = False

    def start(self) -> None:
        if not self._open:
            raise DeviceError("simulated module: not connected (call open() first)")
        self._running = True
        self._last = self._started = self.session.context.clock.now()

    def stop(self) -> None:
        self._running = False

    def read_outputs(self) -> OutputBlock:
        if not self._open:
            raise DeviceError("simulated module: not connected (call open() first)")
        now = self.session.now("module")
        if self.disconnect_at_s is not None and self._running and now >= self._started + self.disconnect_at_s:
            self._open = self._running = False
            raise DeviceDisconnected("simulated module: the link is gone (simulated disconnect)")
        if not self._running:
            self._last = now
            return OutputBlock.empty(self.unit, self.output_columns)
        t = _grid_between(self._origin, self.sample_rate_hz, self._last, now)
        self._last = now
        # Drawn for every sample, so losses do not shift the noise.
        outputs = np.hstack([rig.outputs(t) for rig in self._rigs])
        if self.drop_probability > 0 and len(t):
            kept = self.session.drop_rng.random(len(t)) >= self.drop_probability
            lost = int(np.count_nonzero(~kept))
            return OutputBlock(t[kept], outputs[kept], self.unit, lost)
        return OutputBlock(t, outputs, self.unit)


class SimLevel(LevelInput):
    """The extra step's reading, drawn by the rig from its true dpsi - dlambda2."""

    def __init__(self, settings: dict, context: DeviceContext):
        self.session = SimSession.shared(settings, context)
        self.info = DeviceInfo("level", PLUGIN, model="virtual level")

    def read_level(self) -> LevelCheck:
        return self.session.rig.level_reading()
