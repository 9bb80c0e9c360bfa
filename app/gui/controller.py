"""The session controller: devices, the one running job, the live data and the results.

The main window and the wizard both drive it; it owns every worker thread and stops
them on shutdown (quit + wait), so no QThread outlives the window.
"""
from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal

from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.comparison import corrected_static
from triadcal.app.session.devices import ConnectedDevices
from triadcal.app.session.jobs import StreamCheck, acquire_trajectory
from triadcal.app.session.live_buffer import LiveBuffer
from triadcal.app.session.live_static import LiveStatic, StaticSnapshot
from triadcal.app.session.multi_module import CalibratedSession
from triadcal.app.session.opened_file import OpenedFile, open_file
from triadcal.app.session.profile import DeviceChoice, Profile
from triadcal.app.session.report_units import DISPLAYED
from triadcal.app.session.settings import SessionResults, SessionSettings, safe_file_name
from triadcal.app.session.simulated_session import (
    SESSION_ON_SIMULATOR_ONLY,
    SIMULATED_DEVICE,
    ModuleSnapshots,
    record_fixture_session,
)
from triadcal.app.userdirs import history_db_path, recordings_dir
from triadcal.estimator.dynamic import DynamicCalibrator, EstimateTrack
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.static import calibrate_static
from triadcal.plugins.manager import PluginSet

from .workers import Worker, WorkerThread

# The noise the plans are predicted for until the connect step has measured it
# (the simulated module's preset).
ASSUMED_NOISE_MG = 15.0
THREAD_END_MS = 5000  # a job's thread ends right after its outcome; longer is a job that left work behind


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
        self.devices: ConnectedDevices | None = None
        self.settings = SessionSettings.from_profile(profile)
        self.session = SessionResults()
        self.buffer = LiveBuffer(120_000)
        self.estimates = EstimateTrack(DISPLAYED)  # the dynamic filter's, per snapshot (a session: one module's)
        self.module_estimates: dict[str, EstimateTrack] = {}  # a multi-module session's, per serial
        self.static_estimates = EstimateTrack(DISPLAYED)  # the static method's, per completed position
        self.stream_check: StreamCheck | None = None  # the connect step's, for these devices
        self.truth: CalibrationResult | None = None  # known in the virtual lab only
        self._job: WorkerThread | None = None
        self._job_name = ""
        self._on_success: Callable | None = None
        self._finished_jobs: list[WorkerThread] = []
        self._phase = ""

    # --- devices ------------------------------------------------------------------
    def connect_devices(self, choices: dict[str, DeviceChoice] | None = None) -> bool:
        self.disconnect_devices()
        self.stream_check = None
        choices = choices or self.profile.devices
        try:
            self.devices = ConnectedDevices.open(self.plugins.registry, choices, instant=self.instant)
        except Exception as exc:  # a plugin's failure to open is shown, never raised into Qt
            self.log.emit(f"connect failed: {exc}")
            self.connect_failed.emit(str(exc))
            self.connected_changed.emit(False)
            return False
        mode = "instant" if self.instant else "real time"
        self.log.emit(f"connected ({mode}): {self.devices.describe()}")
        self.connected_changed.emit(True)
        return True

    def disconnect_devices(self) -> None:
        if self.devices is None:
            return
        self.abort()
        self.devices.close()
        self.devices = None
        self.stream_check = None
        self.log.emit("disconnected")
        self.connected_changed.emit(False)

    @property
    def noise_mg(self) -> float:
        """The noise at rest the plans are predicted for: the stream check's mean over the axes."""
        return float(np.mean(self.stream_check.noise_mg)) if self.stream_check is not None else ASSUMED_NOISE_MG

    # --- jobs -----------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self._job is not None

    @property
    def running_worker(self) -> Worker | None:
        """The running job's listener: its signals may be connected directly, to act in the job's thread."""
        return self._job.worker if self._job is not None else None

    def start_job(self, name: str, job: Callable, on_success: Callable[[object], None] | None = None,
                  streams: bool = False) -> bool:
        """Run `job(listener)` in a worker thread; one job at a time. A job that `streams`
        starts the live plots afresh on its own time axis."""
        if self._job is not None:
            self.log.emit(f"{name}: another job is still running")
            return False
        if streams:
            self.buffer.clear()
        thread = WorkerThread(job, name, self.buffer, parent=self)
        worker = thread.worker
        # Bound methods of this QObject (it lives in the GUI thread): queued connections.
        worker.message.connect(self._on_message)
        worker.latest.connect(self._on_latest)
        worker.progress.connect(self._on_progress)
        worker.estimate.connect(self._on_estimate)
        worker.phase.connect(self._on_phase)
        worker.succeeded.connect(self._on_succeeded)
        worker.failed.connect(self._on_failed)
        worker.aborted.connect(self._on_aborted)
        self._job, self._job_name, self._on_success = thread, name, on_success
        self._phase = name
        self.busy_changed.emit(True)
        thread.start()
        return True

    def _on_message(self, text: str) -> None:
        self.log.emit(text)

    def _on_progress(self, elapsed: float, total: float, unit: str) -> None:
        self.progress.emit(self._phase or self._job_name, elapsed, total, unit)

    def _on_phase(self, name: str) -> None:
        self._phase = name

    def _on_estimate(self, snapshot) -> None:
        if isinstance(snapshot, ModuleSnapshots):
            first = not self.module_estimates
            for serial, own in snapshot.modules.items():
                self.module_estimates.setdefault(serial, EstimateTrack(DISPLAYED)).add(own)
            if first:
                self.estimates = self.module_estimates[next(iter(snapshot.modules))]
                self.live_modules_changed.emit(list(snapshot.modules))
            return
        (self.static_estimates if isinstance(snapshot, StaticSnapshot) else self.estimates).add(snapshot)

    def _clear_estimates(self) -> None:
        """A new run or track: no estimates yet, and no modules to choose between."""
        self.estimates, self.module_estimates = EstimateTrack(DISPLAYED), {}
        self.static_estimates.clear()
        self.live_modules_changed.emit([])

    def show_module_estimates(self, serial: str) -> None:
        """The estimate plots follow this module of a multi-module session from now on."""
        if serial in self.module_estimates:
            self.estimates = self.module_estimates[serial]

    def _on_succeeded(self, result) -> None:
        self._finish(True, "done", result)

    def _on_failed(self, message: str) -> None:
        self._finish(False, message)

    def _on_aborted(self) -> None:
        self._finish(False, "aborted")

    def _finish(self, ok: bool, message: str, result=None) -> None:
        thread, name, on_success = self._job, self._job_name, self._on_success
        if thread is None:
            return
        # The worker emitted its outcome last, so its thread is ending now; bounded all the same,
        # since a GUI thread blocked in C++ is a window that never answers again.
        if not thread.thread.wait(THREAD_END_MS):
            self.log.emit(f"{name}: its thread did not end within {THREAD_END_MS / 1000:g} s of its outcome; "
                          "it is stopped when the window closes")
        self._job = None
        # Keep the QObjects alive until the next job, and any thread still running until it ends.
        self._finished_jobs = [t for t in self._finished_jobs if t.thread.isRunning()] + [thread]
        if ok and on_success is not None:
            on_success(result)
        self.log.emit(f"{name}: {message}")
        self.busy_changed.emit(False)
        self.job_finished.emit(name, ok, message)

    def _on_latest(self, t, angles_rad, outputs) -> None:
        self.readout.emit(angles_rad * 57.29577951308232, outputs)

    def pause(self, paused: bool) -> None:
        if self._job is not None:
            self._job.worker.set_paused(paused)
            self.log.emit("paused" if paused else "resumed")

    def abort(self) -> None:
        if self._job is not None:
            self.log.emit(f"{self._job.worker.name}: abort requested")
            self._job.worker.set_paused(False)
            self._job.worker.request_stop()

    def shutdown(self) -> None:
        """Stop every thread (quit + wait) and close the devices: for closeEvent and tests."""
        if self._job is not None:
            self._job.stop()
        for thread in self._finished_jobs:
            thread.stop()
        self._job = None
        if self.devices is not None:
            self.devices.close()
            self.devices = None

    # --- the calibration run ---------------------------------------------------------
    def run_procedures(self, methods: tuple[str, ...]) -> bool:
        """Run the chosen procedures back to back in the order given, each calibrated as soon
        as its recording ends; both estimate live: the dynamic filter at every step, the static
        method after every completed position (app.session.live_static), in the job's thread."""
        if self.devices is None:
            self.log.emit("connect the devices first")
            return False
        if self.settings.fixture_path is not None:
            return self._run_fixture_session()
        settings, devices = self.settings, self.devices
        plans = {"static": settings.static_plan, "dynamic": settings.dynamic_law}
        missing = [m for m in methods if plans.get(m) is None]
        if missing or not methods:
            self.log.emit(f"no plan chosen for {', '.join(missing) or 'any procedure'}")
            return False
        self.buffer.clear()
        self._clear_estimates()
        self.session = SessionResults()
        meta = settings.meta()
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        folder = self.recording_root / f"{stamp}-{safe_file_name(settings.serial) or 'module'}"
        versions = self.plugins.versions()

        def job(listener):
            out = SessionResults()
            for method in methods:
                listener.on_phase(f"{method} procedure")
                listener.on_message(f"{method} procedure: started")
                self.buffer.clear()
                live = DynamicCalibrator(meta) if method == "dynamic" else LiveStatic(plans[method], meta)
                recorder = Recorder(folder / method, meta=meta, plugins=versions,
                                    settings={"method": method, "devices": devices.describe()})
                run = acquire_trajectory(devices, plans[method], meta, listener, live, label=method, recorder=recorder)
                out.runs[method] = run
                out.recordings[method] = recorder.directory
                listener.on_message(f"{method}: estimating from {run.samples} samples")
                if method == "dynamic":
                    out.results[method] = live.result()
                    out.tracks[method] = live.track
                else:
                    out.results[method] = calibrate_static(run)
            if {"static", "dynamic"} <= out.results.keys():
                corrected = corrected_static(out.runs["static"], out.results["dynamic"])
                if corrected is not None:
                    out.results["static corrected"] = corrected
            return out

        return self.start_job("calibration", job, self._take_results, streams=True)

    def _run_fixture_session(self) -> bool:
        """The fixture's triads in one dynamic run on the simulated module (SESSION_ON_SIMULATOR_ONLY), each
        one's filter live, then calibrated jointly."""
        settings, module = self.settings, self.devices.choices["module"]
        if module.device != SIMULATED_DEVICE:
            self.log.emit(f"{SESSION_ON_SIMULATOR_ONLY}: connect the simulated devices, or clear the fixture")
            return False
        if settings.dynamic_law is None:
            self.log.emit("a fixture's session runs the dynamic procedure: choose a dynamic plan")
            return False
        if settings.static_plan is not None:
            self.log.emit("a fixture's session runs the dynamic procedure only; the static plan is not run")
        self.session = SessionResults()
        self._clear_estimates()
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        folder = self.recording_root / f"{stamp}-session"
        devices, fixture, law, meta = self.devices, settings.fixture_path, settings.dynamic_law, settings.meta()
        registry, versions = self.plugins.registry, self.plugins.versions()
        return self.start_job("calibration", lambda listener: record_fixture_session(
            devices, registry, fixture, law, meta, folder, listener, versions), self._take_modules, streams=True)

    # --- files opened without a stand ---------------------------------------------------
    def open_file(self, path) -> bool:
        """Read a run, a recording, a result or an estimate track in a worker, then show it in
        the views a live run fills (the streams, the estimates, the results)."""
        return self.start_job("open", lambda listener: open_file(path, listener), self._show_opened)

    def _show_opened(self, opened: OpenedFile) -> None:
        if opened.session is not None or opened.run is not None:
            self._clear_estimates()  # another session's or run's estimates would pass for this one's
        if opened.session is not None:
            self._take_modules(opened.session)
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

    def _take_modules(self, calibrated: CalibratedSession) -> None:
        self.session = SessionResults(modules=calibrated)
        for serial, warnings in calibrated.result.warnings.items():
            for warning in warnings:
                self.log.emit(f"warning: {serial}: {warning}")
        self.results_changed.emit()

    def _take_results(self, out: SessionResults) -> None:
        self.session = out
        if self.truth is not None:
            out.results["truth"] = self.truth
        self.results_changed.emit()


def _columns(names: tuple[str, ...], row: np.ndarray, wanted: tuple[str, ...]) -> np.ndarray:
    """A track row's values in the order of `wanted`, NaN for a name the file lacks."""
    index = {n: i for i, n in enumerate(names)}
    return np.array([row[index[n]] if n in index else np.nan for n in wanted])
