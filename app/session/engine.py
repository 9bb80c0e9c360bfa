"""The lab session's engine (Qt-free): the devices, the steps of a calibration and their results.

One engine serves the window (in a process of its own, app.session.engine_process) and the command
line (`triadcal run`, in its own process). Every step is a method `step(listener, *args)` that reports
to a JobListener and returns what the step found; the engine keeps what later steps need (the
connected devices, the session's runs and results), so a caller only passes its choices in:

    connect -> check_streams -> move (home) -> move (90 deg) and read_level -> plan_* -> calibrate -> save

`open_file` and `save` also serve a session opened from disk, `calibrate_fixture` a fixture of several
modules on the simulated module.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field, replace
from datetime import datetime
from pathlib import Path

from triadcal.app.recording.recorder import Recorder
from triadcal.estimator.dynamic import DynamicCalibrator
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.plan_optimise import PlanCancelled
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import StandLimits, device_warnings
from triadcal.plugins.manager import PluginSet, load_plugins

from .comparison import corrected_static
from .devices import ConnectedDevices
from .job_listener import JobAborted, JobListener, should_stop_after_pause
from .jobs import acquire_trajectory, move_and_settle, stream_check
from .live_static import LiveStatic
from .opened_file import OpenedFile, open_file
from .planning import PlanComparison, PlanningConditions, compare_plans, proposed_oscillation, shortest_oscillation
from .profile import DeviceChoice
from .save import save_session
from .save_modules import save_modules
from .settings import SessionResults, SessionSettings, safe_file_name
from .simulated_session import SESSION_ON_SIMULATOR_ONLY, SIMULATED_DEVICE, record_fixture_session
from .stream_timing import StreamCheck


@dataclass(frozen=True)
class EngineSpec:
    """What the engine is built from, picklable for its process: the plugins by module name (the
    window's own set, loaded again there), where runs are recorded and the history kept."""

    plugin_modules: dict[str, str]
    recording_root: Path
    history_db: str | None = None

    @classmethod
    def of(cls, plugins: PluginSet, recording_root: Path, history_db=None) -> EngineSpec:
        modules = {}
        for status in plugins.statuses:
            if status.loaded:
                plugin = plugins.manager.get_plugin(status.name)
                modules[status.name] = getattr(plugin, "__name__", type(plugin).__module__)
        return cls(modules, Path(recording_root), None if history_db is None else str(history_db))


@dataclass(frozen=True)
class DeviceSummary:
    """What the window shows and plans by of the devices the engine connected."""

    description: str
    choices: dict[str, DeviceChoice]
    limits: StandLimits
    sample_rate_hz: float
    has_level: bool
    instant: bool

    def describe(self) -> str:
        return self.description


@dataclass
class Engine:
    spec: EngineSpec
    plugins: PluginSet = field(init=False)
    devices: ConnectedDevices | None = None
    session: SessionResults = field(default_factory=SessionResults)

    def __post_init__(self) -> None:
        self.plugins = load_plugins(discover=False, extra={name: importlib.import_module(module)
                                                           for name, module in self.spec.plugin_modules.items()})

    # --- devices ----------------------------------------------------------------------
    def connect(self, listener: JobListener, choices: dict[str, DeviceChoice], instant: bool) -> DeviceSummary:
        """Open the chosen devices (closing any open ones); a plugin's failure to open is raised as is."""
        self.disconnect(listener)
        self.devices = ConnectedDevices.open(self.plugins.registry, choices, instant=instant)
        d = self.devices
        listener.on_message(f"connected ({'instant' if instant else 'real time'}): {d.describe()}")
        for line in device_warnings(d.stand, d.module, d.level):
            listener.on_message(f"warning: {line}")
        return DeviceSummary(d.describe(), dict(d.choices), d.stand.limits, d.module.sample_rate_hz,
                             d.level is not None, instant)

    def disconnect(self, listener: JobListener) -> None:
        if self.devices is not None:
            self.devices.close()
            self.devices = None
            listener.on_message("disconnected")

    def _devices(self) -> ConnectedDevices:
        if self.devices is None:
            raise RuntimeError("the devices are not connected: connect them first")
        return self.devices

    def check_streams(self, listener: JobListener, seconds: float, K_nominal) -> StreamCheck:
        return stream_check(self._devices(), seconds, K_nominal, listener)

    def move(self, listener: JobListener, lambda1_rad: float, lambda2_rad: float) -> tuple[float, float]:
        """Move the stand and wait until it holds still (home: 0, 0; the extra step: 90 deg, 0)."""
        return move_and_settle(self._devices(), lambda1_rad, lambda2_rad, listener)

    def read_level(self, listener: JobListener) -> LevelCheck:
        devices = self._devices()
        if devices.level is None:
            raise RuntimeError("no level device is connected: enter the reading by hand")
        return devices.level.read_level()

    # --- planning -----------------------------------------------------------------------
    def _conditions(self, settings: SessionSettings, noise_mg: float) -> PlanningConditions:
        devices = self._devices()
        return PlanningConditions(settings, devices.stand.limits, devices.module.sample_rate_hz, noise_mg)

    def plan_oscillation(self, listener: JobListener, settings: SessionSettings, law: HarmonicLaw,
                         noise_mg: float) -> float | None:
        """The shortest oscillation of `law` whose bound meets the requirement (None: none up to the longest)."""
        return shortest_oscillation(settings, law, self._devices().module.sample_rate_hz, noise_mg)

    def plan_check(self, listener: JobListener, settings: SessionSettings, seed_law: HarmonicLaw | None, shortest,
                   noise_mg: float, propose: bool) -> tuple[float | None, PlanComparison | None]:
        """Both plans' predicted accuracy (None without a dynamic plan); with `propose`, the seed's law first
        cut or lengthened to the oscillation that meets the requirement (returned too: None when none does
        up to the longest)."""
        if seed_law is None:
            return None, None
        needed, law = self.plan_proposal(listener, settings, seed_law, noise_mg) if propose else (None, seed_law)
        return needed, compare_plans(self._conditions(settings, noise_mg), law, shortest)

    def plan_proposal(self, listener: JobListener, settings: SessionSettings, seed_law: HarmonicLaw,
                      noise_mg: float) -> tuple[float | None, HarmonicLaw]:
        """The oscillation the bound needs for the requirement, and the seed's law cut or lengthened to
        it with the margin (as set when none up to the longest meets it)."""
        needed = self.plan_oscillation(listener, settings, seed_law, noise_mg)
        return needed, seed_law if needed is None else replace(seed_law, oscillation_s=proposed_oscillation(needed))

    def plan_search(self, listener: JobListener, settings: SessionSettings, seed_law: HarmonicLaw, noise_mg: float,
                    iterations: int, population: int) -> PlanComparison:
        """The shortest plan for the requirement within the stand's limits, with progress; Abort cancels it."""
        try:
            return compare_plans(self._conditions(settings, noise_mg), seed_law, search=True, iterations=iterations,
                                 population=population,
                                 progress=lambda step, steps: listener.on_progress(step, steps, "steps"),
                                 should_stop=lambda: should_stop_after_pause(listener))
        except PlanCancelled:
            raise JobAborted() from None

    # --- the calibration run --------------------------------------------------------------
    def calibrate(self, listener: JobListener, settings: SessionSettings,
                  truth=None) -> SessionResults:
        """The chosen procedures back to back in the session's order, each recorded while it runs and
        calibrated as soon as it ends; both estimate live (the dynamic filter at every step, the static
        method after every completed position); with both, the static run corrected by the dynamic
        run's levelling too. `truth` (the virtual lab's) is kept beside the results."""
        devices, meta = self._devices(), settings.meta()
        plans = {"static": settings.static_plan, "dynamic": settings.dynamic_law}
        methods = settings.methods()
        if not methods:
            raise RuntimeError("no plan chosen for any procedure")
        folder = self._recording_folder(safe_file_name(settings.serial) or "module")
        versions = self.plugins.versions()
        out = SessionResults()
        for method in methods:
            listener.on_phase(f"{method} procedure")
            listener.on_message(f"{method} procedure: started")
            live = DynamicCalibrator(meta) if method == "dynamic" else LiveStatic(plans[method], meta)
            recorder = Recorder(folder / method, meta=meta, plugins=versions,
                                settings={"method": method, "devices": devices.describe()})
            run = acquire_trajectory(devices, plans[method], meta, listener, live, label=method, recorder=recorder)
            out.runs[method], out.recordings[method] = run, recorder.directory
            listener.on_message(f"{method}: estimating from {run.samples} samples")
            if method == "dynamic":
                out.results[method], out.tracks[method] = live.result(), live.track
            else:
                out.results[method] = calibrate_static(run)
        if {"static", "dynamic"} <= out.results.keys():
            corrected = corrected_static(out.runs["static"], out.results["dynamic"])
            if corrected is not None:
                out.results["static corrected"] = corrected
        if truth is not None:
            out.results["truth"] = truth
        self.session = out
        return out.for_view()

    def calibrate_fixture(self, listener: JobListener, settings: SessionSettings) -> SessionResults:
        """The fixture's triads in one dynamic run on the simulated module, each one's filter live, then
        calibrated jointly (SESSION_ON_SIMULATOR_ONLY)."""
        devices = self._devices()
        if devices.choices["module"].device != SIMULATED_DEVICE:
            raise RuntimeError(f"{SESSION_ON_SIMULATOR_ONLY}: connect the simulated devices, or clear the fixture")
        if settings.dynamic_law is None:
            raise RuntimeError("a fixture's session runs the dynamic procedure: choose a dynamic plan")
        if settings.static_plan is not None:
            listener.on_message("a fixture's session runs the dynamic procedure only; the static plan is not run")
        calibrated = record_fixture_session(devices, self.plugins.registry, settings.fixture_path,
                                            settings.dynamic_law, settings.meta(), self._recording_folder("session"),
                                            listener, self.plugins.versions())
        self.session = SessionResults(modules=calibrated)
        return self.session.for_view()

    def _recording_folder(self, name: str) -> Path:
        return self.spec.recording_root / f"{datetime.now():%Y%m%d-%H%M%S}-{name}"

    # --- files ------------------------------------------------------------------------------
    def open_file(self, listener: JobListener, path: Path) -> OpenedFile:
        """A run, recording, result, track or session folder from disk; a session or a result becomes
        the session's results (a result beside those there, to compare with)."""
        opened = open_file(path, listener)
        if opened.session is not None:
            self.session = SessionResults(modules=opened.session)
        elif opened.result is not None:
            self.session = replace(self.session, results={**self.session.results,
                                                          opened.result.method: opened.result})
        return opened

    def save(self, listener: JobListener, folder: Path, settings: SessionSettings, chosen: str,
             what: dict[str, bool], stand: str) -> list[Path]:
        """The wizard's Save: results, calibration file, report, recordings and the history entry;
        `chosen` the method the calibration file takes, `stand` what the records name the stand."""
        if self.session.modules is not None:
            return save_modules(folder, self.session.modules, settings.operator, stand, settings.requirement(),
                                settings.coverage_k, what, listener, self.spec.history_db)
        return save_session(folder, settings.serial, settings.operator, stand, chosen, self.session, settings,
                            what, listener, self.spec.history_db)

    def close(self) -> None:
        if self.devices is not None:
            self.devices.close()
            self.devices = None
