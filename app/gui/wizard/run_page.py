"""Step 6: run the chosen procedures in the order chosen; the live plots in the main window follow them."""
from __future__ import annotations

from datetime import datetime, timedelta

from PySide6.QtWidgets import QApplication, QComboBox, QGridLayout, QHBoxLayout, QLabel, QProgressBar, QPushButton

from ..run_panel import RunPanel
from .common import StepPage

ORDERS = {"static first": True, "dynamic first": False}  # the combo's text: SessionSettings.static_first


class RunPage(StepPage):
    def __init__(self, controller, now=datetime.now):
        super().__init__(controller, "6. Run", (
            "Choose the order and press Start. Keep clear of the stand while it moves. The Live streams tab shows "
            "the outputs, angles and rates; the Estimates tab shows both methods live: the dynamic filter's "
            "estimates converging with their ±sigma bands (regime I still, regime II oscillation) and the static "
            "estimate after every completed position. Pause holds the job, Abort stops the stand."))
        self._now = now  # the wall clock of the predicted finish (a test gives its own)
        self.order = QComboBox()
        self.order.addItems(list(ORDERS))
        self.order.currentTextChanged.connect(self._on_order)
        self.start_button = QPushButton("&Start")
        self.start_button.clicked.connect(self._start)
        self.panel = RunPanel()
        self.panel.abort_requested.connect(controller.abort)
        self.panel.pause_toggled.connect(controller.pause)
        self.plan_label = QLabel("")
        self.plan_label.setWordWrap(True)
        self.procedures = QGridLayout()  # per procedure: name, progress bar, time left and predicted finish
        self.bars: dict[str, QProgressBar] = {}
        self.finish_labels: dict[str, QLabel] = {}
        self.finished = False
        self._ran: tuple | None = None  # the plan of the last finished run, and what it said
        row = QHBoxLayout()
        row.addWidget(QLabel("order"))
        row.addWidget(self.order)
        row.addWidget(self.start_button)
        row.addStretch(1)
        layout = self.body()
        layout.addWidget(self.plan_label)
        layout.addLayout(row)
        layout.addLayout(self.procedures)
        layout.addWidget(self.panel)
        layout.addStretch(1)
        layout.addWidget(self.check)
        controller.progress.connect(self._on_progress)

    def initializePage(self) -> None:
        self.order.setCurrentText(next(k for k, v in ORDERS.items() if v == self.controller.settings.static_first))
        self._show_plan()
        # Back here after the run, its plan unchanged: the run that was made, not a fresh "press Start".
        if self.finished and self._ran is not None and self._ran[0] == self._plan_key():
            self._show_done(self._ran[1])
            return
        self.finished = False
        self.set_check("press Start", None)

    def _plan_key(self) -> tuple:
        s = self.controller.settings
        return s.methods(), s.static_plan, s.dynamic_law, s.fixture_path

    def _on_order(self, text: str) -> None:
        self.controller.settings.static_first = ORDERS[text]
        self._show_plan()

    def _durations(self) -> dict[str, float]:
        s = self.controller.settings
        plans = {"static": s.static_plan, "dynamic": s.dynamic_law}
        return {m: plans[m].duration_s for m in s.methods()}

    def _show_plan(self) -> None:
        s = self.controller.settings
        names = {"static": f"{len(s.static_plan.positions_rad)} positions, " if s.static_plan else "",
                 "dynamic": f"{s.dynamic_plan_name}, "}
        durations = self._durations()
        self.plan_label.setText("To run: " + "; then ".join(f"{m} ({names[m]}{d:.0f} s)" for m, d in durations.items()))
        while self.procedures.count():
            self.procedures.takeAt(0).widget().deleteLater()
        self.bars, self.finish_labels = {}, {}
        for row, (method, duration) in enumerate(durations.items()):
            bar = QProgressBar()
            bar.setRange(0, 1000)
            bar.setFormat(f"{method}: %p %")
            label = QLabel(f"{duration:.0f} s of run")
            self.procedures.addWidget(bar, row, 0)
            self.procedures.addWidget(label, row, 1)
            self.bars[method], self.finish_labels[method] = bar, label
        self.procedures.setColumnStretch(0, 1)

    def _on_progress(self, what: str, elapsed: float, total: float, unit: str) -> None:
        method = what.split()[0]
        if what != f"{method} procedure" or method not in self.bars:
            return  # another step's job
        self.panel.set_running(True, what)
        self.panel.show_progress(elapsed, total)
        order = list(self.bars)
        left = max(0.0, total - elapsed)
        for m in order[:order.index(method)]:
            self.bars[m].setValue(1000)
            self.finish_labels[m].setText("done")
        self.bars[method].setValue(int(round(1000 * min(1.0, elapsed / total))) if total > 0 else 0)
        durations = self._durations()
        for m in order[order.index(method):]:
            if m != method:
                left += durations[m]  # the later procedures' trajectories (their moves to the start come on top)
            self.finish_labels[m].setText(self._predicted(left, m == method, total - elapsed))

    def _predicted(self, until_end_s: float, current: bool, own_left_s: float) -> str:
        finish = "" if self.controller.instant else \
            f", ends at about {(self._now() + timedelta(seconds=until_end_s)):%H:%M:%S}"
        return (f"{max(0.0, own_left_s):.0f} s left" if current else "waiting") + finish

    def _start(self) -> None:
        methods = self.controller.settings.methods()
        self.finished = False
        self._show_plan()
        if self.controller.run_procedures(methods):
            self._pending["calibration"] = self._done
            self.start_button.setEnabled(False)
            self.order.setEnabled(False)
            self.set_check("running...", None)

    def _done(self, ok: bool, message: str) -> None:
        self.panel.set_running(False)
        self.start_button.setEnabled(True)
        self.order.setEnabled(True)
        focus = QApplication.focusWidget()
        if focus is None or not self.isAncestorOf(focus):
            # The focus left with the disabled Start (Back is off during a run too): a keyboard user's
            # Enter must reach the wizard again.
            self.start_button.setFocus()
        self.finished = ok
        if ok:
            session = self.controller.session
            got = f"{len(session.modules.serials)} modules" if session.modules else ", ".join(session.results)
            self._ran = (self._plan_key(), f"finished: results of {got}")
            self._show_done(self._ran[1])

    def _show_done(self, text: str) -> None:
        for m in self.bars:
            self.bars[m].setValue(1000)
            self.finish_labels[m].setText("done")
        self.set_check(text, True)

    def is_done(self) -> bool:
        return self.finished
