"""The run panel: which procedure runs, its progress with the time left, pause and abort, and in a
multi-module session the module whose live estimates the plots show."""
from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QProgressBar, QPushButton, QWidget


class RunPanel(QWidget):
    abort_requested = Signal()
    pause_toggled = Signal(bool)
    module_chosen = Signal(str)  # a multi-module session: whose live estimates the plots show

    def __init__(self, parent=None):
        super().__init__(parent)
        self.procedure = QLabel("no run")
        self.procedure.setMinimumWidth(220)
        self.bar = QProgressBar()
        self.bar.setRange(0, 1000)
        self.bar.setTextVisible(False)
        self.time_left = QLabel("")
        self.time_left.setMinimumWidth(150)
        self.pause = QPushButton("Pause")
        self.pause.setCheckable(True)
        self.pause.toggled.connect(self._on_pause)
        self.abort = QPushButton("Abort")
        self.abort.clicked.connect(self.abort_requested)
        self.module_label = QLabel("estimates of")
        self.module = QComboBox()
        self.module.setToolTip("the module whose live estimates the estimate plots show")
        self.module.currentTextChanged.connect(lambda serial: serial and self.module_chosen.emit(serial))
        layout = QHBoxLayout(self)
        layout.setContentsMargins(6, 2, 6, 2)
        for w in (self.procedure, self.bar, self.time_left, self.module_label, self.module, self.pause, self.abort):
            layout.addWidget(w)
        layout.setStretch(1, 1)
        self._running = False
        self.set_running(False)
        self.set_modules([])

    def set_modules(self, serials: list[str]) -> None:
        """The modules a session estimates live, to choose from; none hides the choice."""
        self.module.blockSignals(True)
        self.module.clear()
        self.module.addItems(serials)
        self.module.blockSignals(False)
        for w in (self.module_label, self.module):
            w.setVisible(bool(serials))

    def _on_pause(self, paused: bool) -> None:
        self.pause.setText("Resume" if paused else "Pause")
        self.pause_toggled.emit(paused)

    def set_running(self, running: bool, procedure: str | None = None) -> None:
        if running != self._running:  # a job starts or ends: the last job's progress is not this one's
            self._running = running
            self.bar.setValue(0)
            self.time_left.setText("")
            if running and procedure is None:
                self.procedure.setText("running")
        if procedure is not None:
            self.procedure.setText(procedure)
        self.pause.setEnabled(running)
        self.abort.setEnabled(running)
        if not running:
            self.pause.setChecked(False)

    def show_progress(self, elapsed: float, total: float, unit: str = "s") -> None:
        fraction = 0.0 if total <= 0 else min(1.0, elapsed / total)
        self.bar.setValue(int(round(fraction * 1000)))
        if unit != "s":  # counted work: steps, modules
            self.time_left.setText(f"{elapsed:.0f} of {total:.0f} {unit}")
            return
        left = max(0.0, total - elapsed)
        self.time_left.setText(f"{elapsed:5.0f} {unit} of {total:.0f} {unit}, {left:.0f} {unit} left")
