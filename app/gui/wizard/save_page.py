"""Step 8: save the calibration file, the report and the raw recordings, and store the
calibration in the history (in a worker: file and database I/O)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
)

from triadcal.app.history import HistoryError, parse_target
from triadcal.app.userdirs import sessions_dir
from triadcal.estimator.methods import METHODS, PREFERENCE

from .common import StepPage


def history_label() -> str:
    """The history checkbox's text: where the calibration goes (never with a password)."""
    try:
        return f"store the calibration in the history ({parse_target(None)})"
    except HistoryError as exc:
        return f"store the calibration in the history ({exc})"


class SavePage(StepPage):
    def __init__(self, controller, default_folder: Path | None = None):
        super().__init__(controller, "8. Save", (
            "Choose a folder and what to save: the calibration file (the module's parameters with the firmware form "
            "f = C (W - b)), the PDF report and the raw recordings. The results of each method are always saved."))
        self.folder = QLineEdit(str(default_folder or sessions_dir()))
        browse = QPushButton("Browse...")
        browse.clicked.connect(self._browse)
        # Asked again here: a session opened from a folder, or made in the virtual lab, comes straight to Save.
        self.operator = QLineEdit()
        self.operator.setPlaceholderText("your name")
        self.serial = QLineEdit()
        self.serial.setPlaceholderText("module serial number")
        for edit in (self.operator, self.serial):
            edit.textChanged.connect(self._update_button)
        self.source = QComboBox()
        self.calibration = QCheckBox("calibration file")
        self.report = QCheckBox("report (PDF)")
        self.recording = QCheckBox("raw recordings (run format) and the filter's estimate track")
        self.history = QCheckBox(history_label())
        for box in (self.calibration, self.report, self.recording, self.history):
            box.setChecked(True)
        self.save_button = QPushButton("Save")
        self.save_button.clicked.connect(self._save)
        self.files = QLabel("")
        self.files.setWordWrap(True)
        self.saved: list[Path] = []
        folder_row = QHBoxLayout()
        folder_row.addWidget(self.folder, 1)
        folder_row.addWidget(browse)
        form = QFormLayout()
        form.addRow("folder", folder_row)
        form.addRow("operator", self.operator)
        form.addRow("module serial number", self.serial)
        self._form = form
        form.addRow("calibration from", self.source)
        layout = self.body()
        layout.addLayout(form)
        for box in (self.calibration, self.report, self.recording, self.history):
            layout.addWidget(box)
        row = QHBoxLayout()
        row.addWidget(self.save_button)
        row.addStretch(1)
        layout.addLayout(row)
        layout.addWidget(self.files)
        layout.addStretch(1)
        layout.addWidget(self.check)

    def initializePage(self) -> None:
        session = self.controller.session
        # A multi-module session is calibrated with the dynamic method (its raw runs are its folder).
        methods = ["dynamic"] if session.modules is not None else [m for m in PREFERENCE
                                                                    if METHODS[m].live and m in session.results]
        self.source.clear()
        self.source.addItems(methods)
        s = self.controller.settings
        self.operator.setText(s.operator)
        self.serial.setText(s.serial)
        self._form.setRowVisible(self.serial, session.modules is None)  # a session's serials are its runs'
        self._update_button()

    def _missing(self) -> list[str]:
        asked = [("operator", self.operator)]
        if self.controller.session.modules is None:
            asked.append(("module serial number", self.serial))
        return [name for name, edit in asked if not edit.text().strip()]

    def _update_button(self) -> None:
        missing = self._missing()
        self.save_button.setEnabled(not missing)
        self.set_check(f"to save, enter the {' and the '.join(missing)}" if missing else "press Save",
                       False if missing else None)

    def _browse(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, "Folder for the calibration", self.folder.text())
        if folder:
            self.folder.setText(folder)

    def _save(self) -> None:
        c = self.controller
        c.settings.operator, c.settings.serial = self.operator.text().strip(), self.serial.text().strip()
        what = {"calibration": self.calibration.isChecked(), "report": self.report.isChecked(),
                "recording": self.recording.isChecked(), "history": self.history.isChecked()}
        stand = c.devices.describe() if c.devices else c.profile.name
        self.run_job("saving", "save", (Path(self.folder.text()), replace(c.settings), self.source.currentText(), what,
                                        stand), self._saved)

    def _saved(self, written: list[Path]) -> None:
        self.saved = written
        self.files.setText("\n".join(p.name for p in written))
        self.set_check(f"saved {len(written)} files in {self.folder.text()}", True)

    def is_done(self) -> bool:
        return bool(self.saved)
