"""The main window: the wizard and the device panel on the left, live plots, results,
plugins and the log in tabs, the run panel at the bottom. A redraw timer copies the live
buffer out at its own pace; nothing here waits for a device or a calculation."""
from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QDockWidget, QMainWindow, QTabWidget, QVBoxLayout, QWidget

from .controller import SessionController
from .device_panel import DevicePanel
from .log_view import LogView
from .plots import EstimatePlots, TracePlots
from .plugin_status import PluginStatusList
from .results_panel import ResultsPanel
from .run_panel import RunPanel

REDRAW_MS = 33  # about 30 frames per second for the streams
INSTANT_REDRAW_MS = 250  # instant runs end in seconds: paint less, so the worker keeps the interpreter
ESTIMATE_FRAMES = 6  # estimates converge slowly: redrawn every sixth frame (5 per second)


class MainWindow(QMainWindow):
    def __init__(self, controller: SessionController, parent=None):
        super().__init__(parent)
        self.controller = controller
        self.setWindowTitle(f"triadcal: MEMS accelerometer triad calibration ({controller.profile.name} profile)")
        self.traces = TracePlots()
        self.estimate_plots = EstimatePlots()
        self.results = ResultsPanel()
        self.plugin_list = PluginStatusList()
        self.plugin_list.show_statuses(controller.plugins.statuses)
        self.log_view = LogView()
        self.tabs = QTabWidget()
        for widget, title in ((self.traces, "Live streams"), (self.estimate_plots, "Estimates"),
                              (self.results, "Results"), (self.plugin_list, "Plugins"), (self.log_view, "Log")):
            self.tabs.addTab(widget, title)
        self.run_panel = RunPanel()
        central = QWidget()
        layout = QVBoxLayout(central)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.tabs, 1)
        layout.addWidget(self.run_panel)
        self.setCentralWidget(central)

        self.device_panel = DevicePanel(controller.plugins.registry, controller.profile)
        self.device_dock = self._dock("Devices", self.device_panel)
        self.wizard_dock: QDockWidget | None = None
        self.wizard = None

        self._build_menu()
        self._connect_controller()
        self._drawn = (-1, -1)
        self._frame = 0
        self.redraw_timer = QTimer(self)
        self.redraw_timer.setInterval(INSTANT_REDRAW_MS if controller.instant else REDRAW_MS)
        self.redraw_timer.timeout.connect(self.redraw)
        self.redraw_timer.start()
        self.resize(1500, 940)

    def _dock(self, title: str, widget) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(title)
        dock.setWidget(widget)
        dock.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetFloatable)
        self.addDockWidget(Qt.LeftDockWidgetArea, dock)
        return dock

    def _build_menu(self) -> None:
        tools = self.menuBar().addMenu("&Tools")
        for text, slot in (("Calibration &wizard", self.show_wizard), ("&Virtual lab...", self.show_virtual_lab),
                           ("&Requirements calculator...", self.show_requirements),
                           ("Calibration &history...", self.show_history)):
            action = QAction(text, self)
            action.triggered.connect(slot)
            tools.addAction(action)
            self.tabs.addAction(action)

    def _connect_controller(self) -> None:
        c = self.controller
        c.log.connect(self.log_view.log)
        c.readout.connect(self.device_panel.show_readout)
        c.progress.connect(self._on_progress)
        c.busy_changed.connect(self._on_busy)
        c.connected_changed.connect(self._on_connected)
        c.results_changed.connect(self.show_results)
        c.job_finished.connect(self._on_job_finished)
        self.device_panel.connect_requested.connect(lambda: c.connect_devices(self.device_panel.choices()))
        self.device_panel.disconnect_requested.connect(c.disconnect_devices)
        self.run_panel.abort_requested.connect(c.abort)
        self.run_panel.pause_toggled.connect(c.pause)

    def _on_connected(self, connected: bool) -> None:
        devices = self.controller.devices
        if connected and devices is not None:
            self.device_panel.show_choices(devices.choices)
            self.device_panel.set_connected(True, f"connected: {devices.describe()}")
        else:
            self.device_panel.set_connected(False, "not connected")

    def _on_progress(self, what: str, elapsed: float, total: float) -> None:
        self.run_panel.set_running(True, what)
        self.run_panel.show_progress(elapsed, total)

    def _on_busy(self, busy: bool) -> None:
        self.run_panel.set_running(busy)

    def _on_job_finished(self, name: str, ok: bool, message: str) -> None:
        self.run_panel.set_running(False, f"{name}: {message}")

    def redraw(self, force: bool = False) -> None:
        """Copy out what changed since the last frame and hand it to the visible plots."""
        c = self.controller
        self._frame += 1
        written, version = c.buffer.version, c.estimates.version
        if self.traces.isVisible() and written != self._drawn[0]:
            self.traces.show_samples(c.buffer.snapshot())
            self._drawn = (written, self._drawn[1])
        if (self.estimate_plots.isVisible() and version != self._drawn[1]
                and (force or self._frame % ESTIMATE_FRAMES == 0)):
            t, names, values, sigma = c.estimates.arrays()
            self.estimate_plots.show_track(t, names, values, sigma, c.settings.nominal)
            spans = c.estimates.regime_spans()
            self.estimate_plots.regimes.set(spans)
            self.traces.regimes.set(spans)
            self._drawn = (self._drawn[0], version)

    def show_results(self) -> None:
        c = self.controller
        self.results.show_results(c.session.results, c.settings.nominal, c.settings.requirement(),
                                  c.settings.known_dR_mm, c.settings.coverage_k)
        if c.truth is not None:
            self.estimate_plots.show_truth(c.truth.flat(), c.settings.nominal)

    # --- tools ------------------------------------------------------------------------
    def show_wizard(self) -> None:
        from .wizard import CalibrationWizard

        if self.wizard is None:
            self.wizard = CalibrationWizard(self.controller, self)
            self.wizard_dock = self._dock("Calibration wizard", self.wizard)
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
        self.redraw_timer.stop()
        self.controller.shutdown()
        super().closeEvent(event)
