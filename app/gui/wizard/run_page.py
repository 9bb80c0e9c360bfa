"""Step 6: run the chosen procedures; the live plots in the main window follow them."""
from __future__ import annotations

from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton

from ..run_panel import RunPanel
from .common import StepPage


class RunPage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "6. Run", (
            "Press Start. Keep clear of the stand while it moves. The Live streams tab shows the outputs, angles and "
            "rates; the Estimates tab shows the dynamic filter's estimates converging with their ±sigma bands "
            "(regime I still, regime II oscillation). Pause holds the job, Abort stops the stand."))
        self.start_button = QPushButton("Start")
        self.start_button.clicked.connect(self._start)
        self.panel = RunPanel()
        self.panel.abort_requested.connect(controller.abort)
        self.panel.pause_toggled.connect(controller.pause)
        self.plan_label = QLabel("")
        self.plan_label.setWordWrap(True)
        self.finished = False
        row = QHBoxLayout()
        row.addWidget(self.start_button)
        row.addStretch(1)
        layout = self.body()
        layout.addWidget(self.plan_label)
        layout.addLayout(row)
        layout.addWidget(self.panel)
        layout.addStretch(1)
        layout.addWidget(self.check)
        controller.progress.connect(self._on_progress)

    def initializePage(self) -> None:
        s = self.controller.settings
        plans = {"static": s.static_plan, "dynamic": s.dynamic_law}
        names = {"static": "", "dynamic": f"{s.dynamic_plan_name}, "}
        self.plan_label.setText("To run: " + "; then ".join(
            f"{m} ({names[m]}{plans[m].duration_s:.0f} s)" for m in s.methods()))
        self.set_check("press Start", None)

    def _on_progress(self, what: str, elapsed: float, total: float) -> None:
        if self.controller.busy:
            self.panel.set_running(True, what)
            self.panel.show_progress(elapsed, total)

    def _start(self) -> None:
        methods = self.controller.settings.methods()
        self.finished = False
        if self.controller.run_procedures(methods):
            self._pending["calibration"] = self._done
            self.start_button.setEnabled(False)
            self.set_check("running...", None)

    def _done(self, ok: bool, message: str) -> None:
        self.panel.set_running(False)
        self.start_button.setEnabled(True)
        self.finished = ok
        if ok:
            got = ", ".join(self.controller.session.results)
            self.set_check(f"finished: results of {got}", True)

    def is_done(self) -> bool:
        return self.finished
