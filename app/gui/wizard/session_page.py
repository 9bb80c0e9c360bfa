"""Step 1: who calibrates which module, its nominal values, the fixture and the accuracy class;
optionally a fixture file of several modules (their serials and lever arms) for a session."""
from __future__ import annotations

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

from triadcal.app.session.simulated_session import SESSION_ON_SIMULATOR_ONLY
from triadcal.resources import resource_dir

from .common import StepPage, spin, triple

EXAMPLE_FIXTURE = resource_dir() / "fixtures" / "example-8.json"

ACCURACY_CLASSES_MG = (1.0, 3.0, 10.0, 30.0, 100.0)


class SessionPage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "1. Session", (
            "Enter who you are and which module you calibrate, the module's nominal scale factors and biases "
            "(datasheet), the lever arm R of the fixture and the accuracy class the module must meet."))
        s = controller.settings
        self.operator = QLineEdit(s.operator)
        self.operator.setPlaceholderText("your name")
        self.serial = QLineEdit(s.serial)
        self.serial.setPlaceholderText("module serial number")
        self.K_row, self.K, _ = triple(s.K_nominal, 1.0, 10000.0, 2, "mV/g")
        self.W0_row, self.W0, _ = triple(s.W0_nominal, -10000.0, 10000.0, 1, "mV")
        self.R_row, self.R, _ = triple(s.R_nominal_mm, -1000.0, 1000.0, 1, "mm")
        self.accuracy = QComboBox()
        self.accuracy.addItems([f"{a:g} mg" for a in ACCURACY_CLASSES_MG])
        self.accuracy.setCurrentText(f"{s.accuracy_class_mg:g} mg")
        self.range_g = spin(s.range_g, 0.5, 200.0, 1, "g")
        self.coverage_k = spin(s.coverage_k, 1.0, 3.0, 1, "", 0.5)
        self.coverage_k.setToolTip("every verdict passes when U = k·u is within the requirement; the planner designs "
                                   "with the same k (2: about 95 %, the ISO/IEC 17025 habit)")
        self.known_offset = QCheckBox("the fixture's chip offset dR is known (consistency check of the dynamic dR)")
        self.dR_row, self.dR, _ = triple(s.known_dR_mm or (-7.0, 15.0, -4.0), -200.0, 200.0, 1, "mm")
        self.known_offset.toggled.connect(self.dR_row.setEnabled)
        self.known_offset.setChecked(s.known_dR_mm is not None)
        self.dR_row.setEnabled(self.known_offset.isChecked())
        self.fixture = QLineEdit(str(s.fixture_path or ""))
        self.fixture.setPlaceholderText("none: one module")
        fixture_browse = QPushButton("Browse...")
        fixture_browse.clicked.connect(self._browse_fixture)
        fixture_example = QPushButton("Example (8 modules)")
        fixture_example.clicked.connect(lambda: self.fixture.setText(str(EXAMPLE_FIXTURE)))
        fixture_row = QHBoxLayout()
        for widget in (self.fixture, fixture_browse, fixture_example):
            fixture_row.addWidget(widget)
        fixture_note = QLabel(f"With a fixture, every module on it is calibrated in one dynamic run, the stand's "
                              f"errors jointly; {SESSION_ON_SIMULATOR_ONLY}.")
        fixture_note.setWordWrap(True)
        form = QFormLayout()
        form.addRow("operator", self.operator)
        form.addRow("module serial number", self.serial)
        form.addRow("nominal K", self.K_row)
        form.addRow("nominal W0", self.W0_row)
        form.addRow("lever arm R from the fixture", self.R_row)
        form.addRow("required accuracy class", self.accuracy)
        form.addRow("measurement range ±", self.range_g)
        form.addRow("coverage factor k (U = k·u)", self.coverage_k)
        form.addRow(self.known_offset)
        form.addRow("known dR = -(dH, dW, dL)", self.dR_row)
        form.addRow("fixture of several modules", fixture_row)
        form.addRow(fixture_note)
        layout = self.body()
        layout.addLayout(form)
        layout.addStretch(1)
        layout.addWidget(self.check)
        for edit in (self.operator, self.serial):
            edit.textChanged.connect(self._update_check)
        self._update_check()

    def initializePage(self) -> None:
        self._update_check()   # a session opened since asks for no serial number
        # A serial recalled from the last session is selected: the next module's, typed, replaces it.
        if self.serial.text():
            self.serial.setFocus()
            self.serial.selectAll()

    def _browse_fixture(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "A fixture: the modules' serials and lever arms",
                                              str(EXAMPLE_FIXTURE.parent), "Fixtures (*.json);;All files (*)")
        if path:
            self.fixture.setText(path)

    def _update_check(self) -> None:
        asked = (("operator", self.operator),) + ((("serial number", self.serial),) if self._one_module() else ())
        missing = [name for name, edit in asked if not edit.text().strip()]
        self.set_check(f"to go on, enter the {' and the '.join(missing)}" if missing else "session complete",
                       None if missing else True)

    def _one_module(self) -> bool:
        """False with a multi-module session's results: each module's serial is its run's."""
        return self.controller.session.modules is None

    def is_done(self) -> bool:
        return bool(self.operator.text().strip() and (self.serial.text().strip() or not self._one_module()))

    def validatePage(self) -> bool:
        s = self.controller.settings
        s.operator, s.serial = self.operator.text().strip(), self.serial.text().strip()
        s.K_nominal, s.W0_nominal, s.R_nominal_mm = self.K(), self.W0(), self.R()
        s.accuracy_class_mg = float(self.accuracy.currentText().split()[0])
        s.range_g = self.range_g.value()
        s.coverage_k = self.coverage_k.value()
        s.known_dR_mm = self.dR() if self.known_offset.isChecked() else None
        # Read by the run's worker (no file I/O here); a defect in it is reported there, in one line.
        s.fixture_path = Path(self.fixture.text().strip()) if self.fixture.text().strip() else None
        r = s.requirement()
        self.controller.log.emit(f"session: {s.operator}, module {s.serial}, class {s.accuracy_class_mg:g} mg; "
                                 f"stand must be level within {r.levelling_arcmin:.2g} arcmin; "
                                 f"verdicts at k = {s.coverage_k:g}")
        return True
