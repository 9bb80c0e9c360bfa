"""The requirements calculator (seed eqs. 6-8): from the class, the range and the peak rate
to the stand's levelling and angle accuracy and the test's required accuracies (Table 2)."""
from __future__ import annotations

import math

from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QHeaderView,
    QLabel,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
)

from triadcal.estimator.model import G_STANDARD
from triadcal.estimator.requirements import stand_requirements

from .wizard.common import spin


class RequirementsDialog(QDialog):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.setWindowTitle("Requirements calculator (seed eqs. 6-8)")
        self.accuracy = spin(10.0, 0.1, 1000.0, 1, "mg")
        self.range_g = spin(2.0, 0.5, 200.0, 1, "g")
        self.rate = spin(75.0, 1.0, 2000.0, 1, "deg/s")
        self.ratio = spin(3.0, 1.0, 10.0, 1)
        form = QFormLayout()
        form.addRow("accuracy class of the triad", self.accuracy)
        form.addRow("measurement range ±", self.range_g)
        form.addRow("stand's peak rate", self.rate)
        form.addRow("test accuracy ratio (class / test error)", self.ratio)
        self.table = QTableWidget(0, 3)
        self.table.setHorizontalHeaderLabels(("requirement", "value", "unit"))
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.Stretch)
        self.table.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeToContents)
        self.note = QLabel("")
        self.note.setWordWrap(True)
        buttons = QDialogButtonBox(QDialogButtonBox.Close)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.table)
        layout.addWidget(self.note)
        layout.addWidget(buttons)
        for box in (self.accuracy, self.range_g, self.rate, self.ratio):
            box.valueChanged.connect(self.recompute)
        self.recompute()
        self.resize(640, 500)

    def recompute(self) -> None:
        r = stand_requirements(self.accuracy.value(), self.range_g.value(), self.rate.value(), self.ratio.value())
        self.table.setRowCount(0)
        for name, value, unit in r.rows():
            row = self.table.rowCount()
            self.table.insertRow(row)
            for col, text in enumerate((name, f"{value:.3g}", unit)):
                self.table.setItem(row, col, QTableWidgetItem(text))
        rate_rad_s = math.radians(r.peak_rate_deg_s)
        self.note.setText(
            f"Eq. 7: a levelling or angle error d leaves up to (1 + 2n) g d = {1 + 2 * r.range_g:g} g d in a static "
            f"calibration; with the test {self.ratio.value():g} times finer than the class, d <= "
            f"{r.levelling_limit_arcmin:.2f} arcmin, rounded down to {r.levelling_arcmin:.2g} arcmin.\n"
            "The test accuracies above follow from eqs. 6 and 8, unrounded; the lever arm's is eq. 8's bound:\n"
            f"dR = g dW0 / lambda'² = {G_STANDARD:.4g} m/s² × {r.dW0_mg:.3g} mg / ({rate_rad_s:.4g} rad/s)² "
            f"= {r.dR_mm:.3g} mm.\n"
            "Seed Table 2 (10 mg, ±2 g, 75 deg/s) gives them rounded: 2', 2', 0.6 mg, 0.012 %, 4', 3.5 mm.\n"
            "Its 3.5 mm is eq. 8 on the rounded 0.6 mg with lambda' taken as 1.3 rad/s (3.48 mm).")
