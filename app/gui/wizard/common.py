"""What every wizard page shares: an instruction, a check line, and jobs run by the controller."""
from __future__ import annotations

from collections.abc import Callable

from PySide6.QtWidgets import QDoubleSpinBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget, QWizardPage

from ..controller import SessionController

OK_STYLE, BAD_STYLE, NEUTRAL_STYLE = "color: #1b7f3b", "color: #b00020", "color: #444"
WARNING_STYLE = "color: #7a4b00; background: #fff3cd; border: 1px solid #e0a800; padding: 6px"


class StepPage(QWizardPage):
    """A page with a title, an instruction and a check line; subclasses define is_done()."""

    def __init__(self, controller: SessionController, title: str, instruction: str):
        super().__init__()
        self.controller = controller
        self.setTitle(title)
        # The instruction lives in the page body: QWizard's subtitle area cuts long text.
        self.instruction = QLabel(instruction)
        self.instruction.setWordWrap(True)
        self.instruction.setStyleSheet("padding-bottom: 6px")
        self.check = QLabel("")
        self.check.setWordWrap(True)
        self._pending: dict[str, Callable[[bool, str], None]] = {}
        controller.job_finished.connect(self._on_job_finished)

    def body(self) -> QVBoxLayout:
        """The page's layout with the instruction on top."""
        layout = QVBoxLayout(self)
        layout.addWidget(self.instruction)
        return layout

    def set_instruction(self, text: str) -> None:
        self.instruction.setText(text)

    def set_check(self, text: str, ok: bool | None, warning: bool = False) -> None:
        """The check line: passed (green), failed (red), neutral; a warning is one the step may go on past."""
        self.check.setText(text)
        self.check.setStyleSheet(WARNING_STYLE if warning else {True: OK_STYLE, False: BAD_STYLE,
                                                                 None: NEUTRAL_STYLE}[ok])
        self.completeChanged.emit()

    def devices(self):
        """The connected devices, or None with the check line saying so."""
        if self.controller.devices is None:
            self.set_check("the devices are not connected: connect them in step 2 (or the Devices panel)", False)
        return self.controller.devices

    def run_job(self, name: str, method: str, args: tuple, on_success: Callable[[object], None],
                on_done: Callable[[bool, str], None] | None = None, streams: bool = False) -> bool:
        """Start `engine.method(listener, *args)` in the engine's process (app.session.engine);
        on_success gets its result in the GUI thread."""
        started = self.controller.start_job(name, method, args, on_success, streams)
        if started:
            self._pending[name] = on_done or (lambda ok, message: None)
            self.set_check(f"{name}: running...", None)
        return started

    def _on_job_finished(self, name: str, ok: bool, message: str) -> None:
        callback = self._pending.pop(name, None)
        if callback is None:
            return
        if not ok:
            self.set_check(f"{name}: {message}", False)
        callback(ok, message)
        self.completeChanged.emit()

    def is_done(self) -> bool:
        return True

    def isComplete(self) -> bool:
        return not self.controller.busy and self.is_done()


def spin(value: float, low: float, high: float, decimals: int = 2, suffix: str = "", step: float = 1.0):
    box = QDoubleSpinBox()
    box.setRange(low, high)
    box.setDecimals(decimals)
    box.setSingleStep(step)
    box.setValue(value)
    if suffix:
        box.setSuffix(f" {suffix}")
    return box


def triple(values, low, high, decimals=2, suffix=""):
    """Three spin boxes in a row (x, y, z) and a getter."""
    row = QWidget()
    layout = QHBoxLayout(row)
    layout.setContentsMargins(0, 0, 0, 0)
    boxes = [spin(v, low, high, decimals, suffix) for v in values]
    for axis, box in zip("xyz", boxes):
        layout.addWidget(QLabel(axis))
        layout.addWidget(box, 1)
    return row, lambda: tuple(b.value() for b in boxes), boxes
