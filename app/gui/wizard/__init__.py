"""The calibration wizard: one page per step, each with an instruction and a check before Next."""
from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QApplication, QPushButton, QWizard

from .connect_page import ConnectPage
from .level_pages import ExtraStepPage, LevelHomePage
from .procedures_page import ProceduresPage
from .results_page import ResultsPage
from .run_page import RunPage
from .save_page import SavePage
from .session_page import SessionPage

PAGE_NAMES = ("session", "connect", "level", "extra", "procedures", "run", "results", "save")


class CalibrationWizard(QWizard):
    """Embedded in the main window's dock (a widget, not a dialog), beside the live plots.
    Keyboard: Enter (or Return) is Next once the step's check has passed, Esc is Back, Tab
    cycles through the step."""

    results_tab_requested = Signal()

    def __init__(self, controller, main_window=None, save_folder=None):
        super().__init__(main_window)
        self.setWindowFlags(Qt.Widget)
        self.setWizardStyle(QWizard.ClassicStyle)
        self.setOption(QWizard.NoCancelButton, True)
        self.setOption(QWizard.NoBackButtonOnLastPage, True)
        choices = main_window.device_choices if main_window is not None else lambda: controller.profile.devices
        pages = (SessionPage(controller), ConnectPage(controller, choices), LevelHomePage(controller),
                 ExtraStepPage(controller), ProceduresPage(controller), RunPage(controller), ResultsPage(controller),
                 SavePage(controller, save_folder))
        self._pages = dict(zip(PAGE_NAMES, pages))
        self._controller = controller
        for page in pages:
            self.addPage(page)
            # After QWizard's own slot, which re-enables Back on every change of a page's completeness.
            page.completeChanged.connect(self._guard_back)
        self.currentIdChanged.connect(self._guard_back)
        self._to_save = False  # set by go_to_save for one step
        # Enter is Next on every page: a focused button takes Space, never Enter (a dialog's buttons would).
        for button in self.findChildren(QPushButton):
            button.setAutoDefault(False)
        self._pages["results"].show_results_requested.connect(self.results_tab_requested)
        controller.busy_changed.connect(self._on_busy)
        self.setMinimumWidth(560)

    def nextId(self) -> int:
        # A session folder opened without a stand has nothing to connect, level or run: Save is next.
        c = self._controller
        if self._to_save or (self.currentPage() is self._pages["session"] and c.session.modules is not None
                             and c.devices is None):
            return self.pageIds()[-1]
        return super().nextId()

    def go_to_save(self) -> None:
        """Straight to the Save step from wherever the wizard is: results opened or made elsewhere (a
        file, a session folder, the virtual lab) need no step before it. Back returns here."""
        if self.currentId() == self.pageIds()[-1]:
            return
        self._to_save = True
        try:
            self.next()
        finally:
            self._to_save = False

    def page_by_name(self, name: str):
        return self._pages[name]

    def _on_busy(self, busy: bool) -> None:
        self.currentPage().completeChanged.emit()  # Next follows the job too; _guard_back runs after it

    def _guard_back(self) -> None:
        # Back is off while a job runs: no step may change the devices under it, and the page that
        # started the job keeps showing it.
        if self._controller.busy:
            self.button(QWizard.BackButton).setEnabled(False)

    def focusNextPrevChild(self, next: bool) -> bool:
        # Tab cycles through the step and the wizard's buttons, as in a dialog: never off into the
        # docks and tabs around it (a tabified dock's hidden panel would take the focus out of sight).
        start = QApplication.focusWidget()
        if start is None or not self.isAncestorOf(start):
            return super().focusNextPrevChild(next)
        widget = start.nextInFocusChain() if next else start.previousInFocusChain()
        while widget is not start:
            if (self.isAncestorOf(widget) and widget.isVisible() and widget.isEnabled()
                    and widget.focusPolicy() & Qt.TabFocus and widget.focusProxy() is None):
                widget.setFocus(Qt.TabFocusReason if next else Qt.BacktabFocusReason)
                return True
            widget = widget.nextInFocusChain() if next else widget.previousInFocusChain()
        return False

    def keyPressEvent(self, event) -> None:
        # A QDialog's Esc would reject (hide) the docked wizard, and its Enter press the focused button.
        key = event.key()
        if key in (Qt.Key_Return, Qt.Key_Enter):
            if self.currentPage().isComplete() and self.currentId() != self.pageIds()[-1]:
                self.next()
            event.accept()
        elif key == Qt.Key_Escape:
            if self.button(QWizard.BackButton).isEnabled() and self.currentId() != self.startId():
                self.back()
            event.accept()
        else:
            super().keyPressEvent(event)
