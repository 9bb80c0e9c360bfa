"""The main window: the wizard and the device panel on the left, live plots, results,
plugins and the log in tabs, the run panel at the bottom; File, Tools and Help menus. A
redraw timer copies the live buffer out at its own pace; nothing here waits for a device
or a calculation (files are read by a worker too)."""
from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QDesktopServices, QKeySequence
from PySide6.QtWidgets import QDockWidget, QFileDialog, QMainWindow, QMessageBox, QTabWidget, QVBoxLayout, QWidget

from triadcal.app.session.opened_file import OpenedFile
from triadcal.app.session.report_units import DISPLAYED, GROUPS

from .about import docs_url, versions_text
from .controller import SessionController
from .device_panel import DevicePanel
from .log_view import LogView
from .module_plots import ModulePlots
from .plots import EstimatePlots, TracePlots
from .plugin_status import PluginStatusList
from .results_panel import ResultsPanel
from .run_panel import RunPanel
from .session_memory import recall_devices, recall_session, remember_devices, remember_session
from .window_settings import WindowSettings

REDRAW_MS = 33  # about 30 frames per second for the streams
OPEN_FILTER = ("Runs, results, calibration files and estimate tracks (*.csv *.json);;"
               "Recording header (header.json);;Multi-module session (session.json);;All files (*)")
INSTANT_REDRAW_MS = 250  # instant runs end in seconds: paint less, so the worker keeps the interpreter
ESTIMATE_FRAMES = 6  # the Across-modules plot: redrawn every sixth frame (5 per second); the estimates, a group a frame


class MainWindow(QMainWindow):
    def __init__(self, controller: SessionController, memory: WindowSettings | None = None, parent=None):
        super().__init__(parent)
        self.controller = controller
        self.memory = memory or WindowSettings()
        recall_session(controller.settings, self.memory)
        self.setWindowTitle(f"triadcal: MEMS accelerometer triad calibration ({controller.profile.name} profile)")
        self.traces = TracePlots()
        self.estimate_plots = EstimatePlots()
        self.estimate_plots.redraw_requested.connect(lambda: self.redraw(force=True))
        self.module_plots = ModulePlots()
        self.results = ResultsPanel()
        self.plugin_list = PluginStatusList()
        self.plugin_list.show_statuses(controller.plugins.statuses)
        self.log_view = LogView()
        self.tabs = QTabWidget()
        for widget, title in ((self.traces, "Live streams"), (self.estimate_plots, "Estimates"),
                              (self.module_plots, "Across modules"),
                              (self.results, "Results"), (self.plugin_list, "Plugins"), (self.log_view, "Log")):
            self.tabs.addTab(widget, title)
        self.run_panel = RunPanel()
        central = QWidget()
        layout = QVBoxLayout(central)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.tabs, 1)
        layout.addWidget(self.run_panel)
        self.setCentralWidget(central)

        registry = controller.plugins.registry
        self.device_panel = DevicePanel(registry, controller.profile)
        self.device_panel.show_choices(recall_devices(controller.profile.name, self.memory, registry))
        self.device_dock = self._dock("Devices", self.device_panel)
        self.wizard_dock: QDockWidget | None = None
        self.wizard = None

        self._build_menu()
        self._connect_controller()
        self._drawn = (-1, -1)
        self._groups_drawn: dict[str, tuple] = {}  # the estimate track's version each plot group shows
        self._next_group = 0
        self._static_drawn = -1
        self._modules_drawn: tuple = ()
        self._frame = 0
        self.redraw_timer = QTimer(self)
        self.redraw_timer.setInterval(INSTANT_REDRAW_MS if controller.instant else REDRAW_MS)
        self.redraw_timer.timeout.connect(self.redraw)
        self.redraw_timer.start()
        self.resize(1500, 940)
        self.memory.restore_window(self)
        self.setAcceptDrops(True)

    def _dock(self, title: str, widget) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(title)
        dock.setWidget(widget)
        dock.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetFloatable)
        self.addDockWidget(Qt.LeftDockWidgetArea, dock)
        return dock

    def _build_menu(self) -> None:
        file_menu = self.menuBar().addMenu("&File")
        for text, slot, keys in (("&Open file...", self.choose_file, QKeySequence.Open),
                                 ("Open &recording or session folder...", self.choose_recording, None),
                                 ("&Save session...", self.show_save_step, QKeySequence.Save)):
            self._action(file_menu, text, slot, keys)
        self.recent_menu = file_menu.addMenu("Recent &files")
        self.recent_menu.aboutToShow.connect(self._fill_recent)
        self._fill_recent()
        file_menu.addSeparator()
        self._action(file_menu, "&Quit", self.close, QKeySequence.Quit)
        tools = self.menuBar().addMenu("&Tools")
        for text, slot in (("Calibration &wizard", self.show_wizard), ("&Virtual lab...", self.show_virtual_lab),
                           ("&Requirements calculator...", self.show_requirements),
                           ("Calibration &history...", self.show_history)):
            self._action(tools, text, slot)
        help_menu = self.menuBar().addMenu("&Help")
        self._action(help_menu, "&Documentation", self.show_docs, QKeySequence.HelpContents)
        self._action(help_menu, "&About triadcal", self.show_about)

    def _action(self, menu, text: str, slot, keys=None) -> QAction:
        action = QAction(text, self)
        action.triggered.connect(slot)
        if keys is not None:
            action.setShortcut(keys)
        menu.addAction(action)
        self.tabs.addAction(action)
        return action

    def _connect_controller(self) -> None:
        c = self.controller
        c.log.connect(self.log_view.log)
        c.readout.connect(self.device_panel.show_readout)
        c.progress.connect(self._on_progress)
        c.busy_changed.connect(self._on_busy)
        c.connected_changed.connect(self._on_connected)
        c.connect_failed.connect(self.device_panel.show_connect_failure)
        c.results_changed.connect(self.show_results)
        c.file_opened.connect(self._on_file_opened)
        c.job_finished.connect(self._on_job_finished)
        self.device_panel.connect_requested.connect(lambda: c.connect_devices(self.device_choices()))
        self.device_panel.disconnect_requested.connect(c.disconnect_devices)
        self.run_panel.abort_requested.connect(c.abort)
        self.run_panel.pause_toggled.connect(c.pause)
        self.run_panel.module_chosen.connect(self._show_module_estimates)
        c.live_modules_changed.connect(self.run_panel.set_modules)
        c.live_modules_changed.connect(self.module_plots.set_modules)

    def device_choices(self):
        """The Devices panel's choices, as the engineer connects them (the panel or the wizard's
        connect step; not the virtual lab's own): remembered for the next start of this profile."""
        choices = self.device_panel.choices()
        remember_devices(choices, self.controller.profile.name, self.memory)
        return choices

    def _on_connected(self, connected: bool) -> None:
        devices = self.controller.devices
        if connected and devices is not None:
            self.device_panel.show_choices(devices.choices)
            self.device_panel.set_connected(True, f"connected: {devices.describe()}")
        else:
            self.device_panel.set_connected(False, "not connected")

    def _on_progress(self, what: str, elapsed: float, total: float, unit: str) -> None:
        self.run_panel.set_running(True, what)
        self.run_panel.show_progress(elapsed, total, unit)

    def _on_busy(self, busy: bool) -> None:
        self.run_panel.set_running(busy)

    def _on_job_finished(self, name: str, ok: bool, message: str) -> None:
        self.run_panel.set_running(False, f"{name}: {message}")

    def _show_module_estimates(self, serial: str) -> None:
        self.controller.show_module_estimates(serial)
        self.redraw(force=True)

    def redraw(self, force: bool = False) -> None:
        """Copy out what changed since the last frame and hand it to the visible plots."""
        c = self.controller
        self._frame += 1
        # The track's identity too: a session's module chosen anew is another track.
        written, version = c.buffer.version, (id(c.estimates), c.estimates.version, c.static_estimates.version)
        if self.traces.isVisible() and written != self._drawn[0]:
            self.traces.show_samples(c.buffer.snapshot())
            self._drawn = (written, self._drawn[1])
        if self.estimate_plots.isVisible() and (force or version != self._drawn[1]):
            self._redraw_estimates(version, force)
        modules = tuple((id(track), track.version) for track in c.module_estimates.values())
        if (self.module_plots.isVisible() and modules != self._modules_drawn
                and (force or self._frame % ESTIMATE_FRAMES == 0)):
            self.module_plots.show_tracks({s: track.arrays() for s, track in c.module_estimates.items()},
                                          c.settings.nominal)
            self._modules_drawn = modules

    def _redraw_estimates(self, version: tuple, force: bool) -> None:
        """One group of the estimate plots a frame, in turn (all of them when forced): a frame that drew
        all six plots held the event loop over 100 ms with eight modules live."""
        c = self.controller
        if force:
            groups = tuple(GROUPS)
        else:
            pending = [g for g in GROUPS if self._groups_drawn.get(g) != version]
            order = list(GROUPS)[self._next_group:] + list(GROUPS)[:self._next_group]
            groups = tuple(g for g in order if g in pending)[:1]
            if not groups:
                self._drawn = (self._drawn[0], version)
                return
            self._next_group = (list(GROUPS).index(groups[0]) + 1) % len(GROUPS)
        self._show_plan_and_requirement()
        if force or c.static_estimates.version != self._static_drawn:
            self.estimate_plots.show_static(*c.static_estimates.arrays(), c.settings.nominal)
            self._static_drawn = c.static_estimates.version
        self.estimate_plots.show_track(*c.estimates.arrays(), c.settings.nominal, groups)
        spans = c.estimates.regime_spans()
        self.estimate_plots.show_regimes(spans, groups)
        self.traces.regimes.set(spans)
        for group in groups:
            self._groups_drawn[group] = version
        if all(self._groups_drawn.get(g) == version for g in GROUPS):
            self._drawn = (self._drawn[0], version)

    def _show_plan_and_requirement(self) -> None:
        """What the estimate plots scale their time axes by, and the sigma the requirement asks for."""
        s = self.controller.settings
        self.estimate_plots.set_plan(s.static_plan.duration_s if s.static_plan else None,
                                     s.dynamic_law.duration_s if s.dynamic_law else None)
        requirement = s.requirement()
        self.estimate_plots.set_requirement({name: requirement.required(name) for name in DISPLAYED}, s.coverage_k)

    def show_results(self) -> None:
        c = self.controller
        if c.session.modules is not None:
            self.results.show_session(c.session.modules, c.settings.requirement(), c.settings.coverage_k)
            return
        self.results.show_results(c.session.results, c.settings.nominal, c.settings.requirement(),
                                  c.settings.known_dR_mm, c.settings.coverage_k,
                                  c.settings.reason_context(c.session.results))
        if c.truth is not None:
            self.estimate_plots.show_truth(c.truth.flat(), c.settings.nominal)

    def show_results_tab(self) -> None:
        """Where the results are shown (once): the wizard's results step points here."""
        self.tabs.setCurrentWidget(self.results)

    # --- files ------------------------------------------------------------------------
    def choose_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open a run, a result, a calibration file or an estimate track",
                                              self.memory.last_folder(), OPEN_FILTER)
        if path:
            self.open_path(path)

    def choose_recording(self) -> None:
        path = QFileDialog.getExistingDirectory(self, "Open a recording or a multi-module session (its folder)",
                                                self.memory.last_folder())
        if path:
            self.open_path(path)

    def open_path(self, path) -> bool:
        """Read a file in a worker and show it where a live run would (no stand needed)."""
        self.memory.add_recent(path)
        return self.controller.open_file(Path(path))

    def dragEnterEvent(self, event) -> None:
        if _dropped_path(event.mimeData()) is not None:
            event.acceptProposedAction()

    def dropEvent(self, event) -> None:
        """A file or folder dropped on the window opens as File > Open would open it."""
        path = _dropped_path(event.mimeData())
        if path is not None:
            event.acceptProposedAction()
            self.open_path(path)

    def _fill_recent(self) -> None:
        self.recent_menu.clear()
        files = self.memory.recent_files()
        for path in files:
            action = self.recent_menu.addAction(path)
            action.triggered.connect(lambda checked=False, p=path: self.open_path(p))
        self.recent_menu.setEnabled(bool(files))

    def _on_file_opened(self, opened: OpenedFile) -> None:
        view = self.traces if opened.run is not None else self.estimate_plots if opened.track is not None \
            else self.results
        self.tabs.setCurrentWidget(view)
        self.redraw(force=True)

    def show_save_step(self) -> None:
        """The wizard's save step: the calibration file, results, report, runs and track."""
        self.show_wizard()
        session = self.controller.session
        if self.controller.busy:
            self.controller.log.emit("save: a job is still running; save when it has ended")
        elif session.results or session.modules is not None:
            self.wizard.go_to_save()
            self.show_results_tab()
        else:
            self.controller.log.emit("nothing to save yet: run a calibration (or open a result) first")

    # --- help -------------------------------------------------------------------------
    def show_docs(self) -> None:
        url = docs_url()
        if url is None or not QDesktopServices.openUrl(url):
            QMessageBox.information(self, "Documentation", "The documentation is the docs/ folder of triadcal's "
                                    "source (docs/gui.md for this window); this installation carries no copy.")

    def about_text(self) -> str:
        return versions_text(self.controller.plugins)

    def show_about(self) -> None:
        QMessageBox.about(self, "About triadcal", self.about_text())

    # --- tools ------------------------------------------------------------------------
    def show_wizard(self) -> None:
        from .wizard import CalibrationWizard

        if self.wizard is None:
            self.wizard = CalibrationWizard(self.controller, self)
            self.wizard.results_tab_requested.connect(self.show_results_tab)
            self.wizard_dock = self._dock("Calibration wizard", self.wizard)
            # The saved layout again, now that it can place this dock too; else beside Devices.
            if not self.memory.restore_window(self):
                self.tabifyDockWidget(self.device_dock, self.wizard_dock)
        self.wizard_dock.show()
        self.wizard_dock.raise_()

    def show_virtual_lab(self) -> None:
        from .virtual_lab import VirtualLabDialog

        VirtualLabDialog(self.controller, self).open()

    def show_requirements(self) -> None:
        from .requirements_dialog import RequirementsDialog

        RequirementsDialog(self).open()

    def show_history(self) -> None:
        """The calibration history database's calibrations of the session's module, in a dialog."""
        from .history_view import HistoryDialog

        HistoryDialog(self.controller.history_db, self.controller.settings.serial.strip(), self).open()

    def closeEvent(self, event) -> None:
        remember_session(self.controller.settings, self.memory)
        self.memory.save_window(self)
        self.memory.sync()
        self.redraw_timer.stop()
        self.controller.shutdown()
        super().closeEvent(event)


def _dropped_path(mime) -> str | None:
    """The first local file or folder dragged; one job runs at a time, so the others are not opened."""
    local = [url for url in mime.urls() if url.isLocalFile()] if mime.hasUrls() else []
    return local[0].toLocalFile() if local else None
