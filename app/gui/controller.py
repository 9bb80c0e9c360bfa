"""The session controller: the window's handle on the engine, which runs in a process of its own.

The devices, the runner, the recorder and every filter live in the engine's process
(app.session.engine, app.session.engine_process); this side sends the engine one job at a time,
polls its events at display rate and turns them into the signals the window draws by: the
streams into the live buffer, the estimates into their tracks, progress, lines and outcomes.
So the window's interpreter only draws, whatever the engine computes.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, QTimer, Signal

from triadcal.app.session.engine import DeviceSummary, Engine, EngineSpec
from triadcal.app.session.engine_process import EngineProcess, Event
from triadcal.app.session.live_buffer import LiveBuffer
from triadcal.app.session.live_static import StaticSnapshot
from triadcal.app.session.multi_module import CalibratedSession
from triadcal.app.session.opened_file import OpenedFile
from triadcal.app.session.profile import DeviceChoice, Profile
from triadcal.app.session.report_units import DISPLAYED
from triadcal.app.session.settings import SessionResults, SessionSettings
from triadcal.app.session.simulated_session import ModuleSnapshots
from triadcal.app.session.stream_timing import StreamCheck
from triadcal.app.userdirs import history_db_path, recordings_dir
from triadcal.estimator.dynamic import EstimateTrack
from triadcal.estimator.results import CalibrationResult
from triadcal.plugins.manager import PluginSet

# The noise the plans are predicted for until the connect step has measured it
# (the simulated module's preset).
ASSUMED_NOISE_MG = 15.0
POLL_MS = 50  # the engine's events, drained at display rate (it sends them as often at most)


class SessionController(QObject):
    log = Signal(str)
    busy_changed = Signal(bool)
    connected_changed = Signal(bool)
    connect_failed = Signal(str)           # why: the plugin's one line
    readout = Signal(object, object)       # angles (deg, 2), outputs (mV, 3)
    progress = Signal(str, float, float, str)  # what runs, elapsed, total, their unit ("s", "modules")
    results_changed = Signal()
    file_opened = Signal(object)           # an app.session.opened_file.OpenedFile, now shown
    job_finished = Signal(str, bool, str)  # name, succeeded, message
    live_modules_changed = Signal(list)    # the serials a session estimates live (empty: one module)

    def __init__(self, plugins: PluginSet, profile: Profile, instant: bool | None = None,
                 recording_root: Path | None = None, history_db: Path | None = None, parent=None):
        super().__init__(parent)
        # Every run is recorded while it runs (crash-safe), one folder per session and method.
        self.recording_root = recording_root or recordings_dir()
        self.history_db = history_db or history_db_path()  # the calibration history (app.history)
        self.plugins = plugins
        self.profile = profile
        self.instant = profile.instant if instant is None else instant
        self.devices: DeviceSummary | None = None
        self.settings = SessionSettings.from_profile(profile)
        self.session = SessionResults()
        self.buffer = LiveBuffer(120_000)
        self.estimates = EstimateTrack(DISPLAYED)  # the dynamic filter's, per snapshot (a session: one module's)
        self.module_estimates: dict[str, EstimateTrack] = {}  # a multi-module session's, per serial
        self.static_estimates = EstimateTrack(DISPLAYED)  # the static method's, per completed position
        self.stream_check: StreamCheck | None = None  # the connect step's, for these devices
        self.truth: CalibrationResult | None = None  # known in the virtual lab only
        self.engine = EngineProcess(Engine, EngineSpec.of(plugins, self.recording_root, self.history_db))
        self._job_name: str | None = None
        self._on_success: Callable | None = None
        self._phase = ""
        self._poll = QTimer(self)
        self._poll.setInterval(POLL_MS)
        self._poll.timeout.connect(self.dispatch)
        self._poll.start()

    # --- devices ------------------------------------------------------------------
    def connect_devices(self, choices: dict[str, DeviceChoice] | None = None,
                        then: Callable[[DeviceSummary], None] | None = None) -> bool:
        """Open the devices in the engine (closing any it has open); job_finished says how it went,
        and `then` gets them once connected."""
        self.stream_check = None

        def take(summary: DeviceSummary) -> None:
            self.devices = summary
            self.connected_changed.emit(True)
            if then is not None:
                then(summary)

        return self.start_job("connect", "connect", (choices or self.profile.devices, self.instant), take)

    def disconnect_devices(self) -> bool:
        if self.devices is None:
            return False
        self.abort()
        self.devices, self.stream_check = None, None
        self.connected_changed.emit(False)
        return self.start_job("disconnect", "disconnect")

    @property
    def noise_mg(self) -> float:
        """The noise at rest the plans are predicted for: the stream check's mean over the axes."""
        return float(np.mean(self.stream_check.noise_mg)) if self.stream_check is not None else ASSUMED_NOISE_MG

    # --- jobs -----------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self._job_name is not None

    def start_job(self, name: str, method: str, args: tuple = (), on_success: Callable[[object], None] | None = None,
                  streams: bool = False) -> bool:
        """Run `engine.method(listener, *args)` in the engine's process; one job at a time. A job that
        `streams` starts the live plots afresh on its own time axis."""
        if self._job_name is not None:
            self.log.emit(f"{name}: another job is still running")
            return False
        if streams:
            self.buffer.clear()
        self.engine.call(method, *args)
        self._job_name, self._on_success, self._phase = name, on_success, name
        self.busy_changed.emit(True)
        return True

    def dispatch(self) -> None:
        """The events the engine sent since the last call, in order (the poll timer calls it)."""
        latest = None
        for event in self.engine.poll():
            handle = getattr(self, f"_on_{event.kind}")
            handle(event)
            if event.kind == "samples":
                latest = event.payload
        if latest is not None:
            t, angles, outputs = latest
            self.readout.emit(np.degrees(angles[-1]), outputs[-1])

    def _on_samples(self, event: Event) -> None:
        self.buffer.append(*event.payload)

    def _on_progress(self, event: Event) -> None:
        self.progress.emit(self._phase or self._job_name or "", *event.payload)

    def _on_message(self, event: Event) -> None:
        self.log.emit(event.payload[0])

    def _on_phase(self, event: Event) -> None:
        self._phase = event.payload[0]

    def _on_estimate(self, event: Event) -> None:
        snapshot = event.payload[0]
        if isinstance(snapshot, ModuleSnapshots):
            first = not self.module_estimates
            for serial, own in snapshot.modules.items():
                self.module_estimates.setdefault(serial, EstimateTrack(DISPLAYED)).add(own)
            if first:
                self.estimates = self.module_estimates[next(iter(snapshot.modules))]
                self.live_modules_changed.emit(list(snapshot.modules))
            return
        (self.static_estimates if isinstance(snapshot, StaticSnapshot) else self.estimates).add(snapshot)

    def _on_succeeded(self, event: Event) -> None:
        self._finish(True, "done", event.payload[0])

    def _on_failed(self, event: Event) -> None:
        message, trace = event.payload
        self.log.emit(f"{self._job_name} failed: {trace}")
        if self._job_name == "connect":
            self.log.emit(f"connect failed: {message}")
            self.connect_failed.emit(message)
            self.connected_changed.emit(False)
        self._finish(False, message)

    def _on_aborted(self, event: Event) -> None:
        self._finish(False, "aborted")

    def _on_died(self, event: Event) -> None:
        self.devices = None
        self.connected_changed.emit(False)
        self._finish(False, event.payload[0])

    def _finish(self, ok: bool, message: str, result=None) -> None:
        name, on_success = self._job_name, self._on_success
        if name is None:
            return
        self._job_name, self._on_success = None, None
        if ok and on_success is not None:
            on_success(result)  # it may start the next job of a chain (the virtual lab's)
        self.log.emit(f"{name}: {message}")
        self.busy_changed.emit(self.busy)
        self.job_finished.emit(name, ok, message)

    def _clear_estimates(self) -> None:
        """A new run or track: no estimates yet, and no modules to choose between."""
        self.estimates, self.module_estimates = EstimateTrack(DISPLAYED), {}
        self.static_estimates.clear()
        self.live_modules_changed.emit([])

    def show_module_estimates(self, serial: str) -> None:
        """The estimate plots follow this module of a multi-module session from now on."""
        if serial in self.module_estimates:
            self.estimates = self.module_estimates[serial]

    def pause(self, paused: bool) -> None:
        if self.busy:
            self.engine.pause(paused)
            self.log.emit("paused" if paused else "resumed")

    def abort(self) -> None:
        if self.busy:
            self.log.emit(f"{self._job_name}: abort requested")
            self.engine.abort()

    def shutdown(self) -> None:
        """Stop the job, close the devices and end the engine's process: for closeEvent and tests."""
        self._poll.stop()
        self.engine.close()
        self.devices = None
        self._job_name = None

    # --- the calibration run ---------------------------------------------------------
    def run_procedures(self, methods: tuple[str, ...]) -> bool:
        """The chosen procedures back to back in the order given, each calibrated as soon as its recording
        ends; both estimate live (app.session.engine.Engine.calibrate). A fixture: its session instead."""
        if self.devices is None:
            self.log.emit("connect the devices first")
            return False
        settings = self.settings
        missing = [m for m in methods if {"static": settings.static_plan, "dynamic": settings.dynamic_law}[m] is None]
        if missing or not methods:
            self.log.emit(f"no plan chosen for {', '.join(missing) or 'any procedure'}")
            return False
        self._clear_estimates()
        self.session = SessionResults()
        if settings.fixture_path is not None:
            return self.start_job("calibration", "calibrate_fixture", (settings,), self._take_results, streams=True)
        return self.start_job("calibration", "calibrate", (settings, self.truth), self._take_results, streams=True)

    # --- files opened without a stand ---------------------------------------------------
    def open_file(self, path) -> bool:
        """Read a run, a recording, a result or an estimate track in the engine, then show it in
        the views a live run fills (the streams, the estimates, the results)."""
        return self.start_job("open", "open_file", (Path(path),), self._show_opened)

    def _show_opened(self, opened: OpenedFile) -> None:
        if opened.session is not None or opened.run is not None:
            self._clear_estimates()  # another session's or run's estimates would pass for this one's
        if opened.session is not None:
            self._take_results(SessionResults(modules=opened.session))
        elif opened.run is not None:
            run = opened.run
            angles = run.angles_rad if run.angles_rad is not None else np.zeros((run.samples, 2))
            self.buffer.clear()
            self.buffer.append(run.t - run.t[0], angles, run.outputs)
            self.settings.K_nominal = run.meta.K_nominal_mV_per_g
            self.settings.W0_nominal = run.meta.W0_nominal_mV
        elif opened.track is not None:
            self._clear_estimates()
            t, _, values, sigma = opened.track.arrays()
            for k, regime in enumerate(opened.track.regimes):
                self.estimates.append(t[k], regime, _columns(opened.track.names, values[k], self.estimates.names),
                                      _columns(opened.track.names, sigma[k], self.estimates.names))
        else:
            self.session.results[opened.result.method] = opened.result
            self.results_changed.emit()
        self.log.emit(f"opened the {opened.kind} {opened.path}")
        self.file_opened.emit(opened)

    def _take_results(self, out: SessionResults) -> None:
        self.session = out
        if out.modules is not None:
            self._log_warnings(out.modules)
        self.results_changed.emit()

    def _log_warnings(self, calibrated: CalibratedSession) -> None:
        for serial, warnings in calibrated.result.warnings.items():
            for warning in warnings:
                self.log.emit(f"warning: {serial}: {warning}")


def _columns(names: tuple[str, ...], row: np.ndarray, wanted: tuple[str, ...]) -> np.ndarray:
    """A track row's values in the order of `wanted`, NaN for a name the file lacks."""
    index = {n: i for i, n in enumerate(names)}
    return np.array([row[index[n]] if n in index else np.nan for n in wanted])

