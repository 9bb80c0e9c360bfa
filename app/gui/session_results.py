"""A multi-module session's results: one row per module (its verdict and parameters, coloured
by U = k·u against the requirement), the shared stand errors, and which module the detailed
verdicts and budgets below show."""
from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QAbstractScrollArea, QComboBox, QHBoxLayout, QLabel, QSizePolicy, QVBoxLayout, QWidget

from triadcal.app.session.multi_module import MODULE_COLUMNS, CalibratedSession, stand_rows
from triadcal.app.session.report_units import LABELS, UNITS, format_value
from triadcal.estimator.requirements import RequirementStatus
from triadcal.estimator.verdict import Verdict, overall

from .table_rows import STATUS_COLOURS, make_table, set_row


class SessionResultsView(QWidget):
    module_chosen = Signal(str)   # the serial whose verdicts and budgets are to be shown in detail

    def __init__(self, parent=None):
        super().__init__(parent)
        self.modules_title = QLabel("")
        self.modules = make_table(("module", "verdict", *(f"{LABELS[n]} ({UNITS[n]})" for n in MODULE_COLUMNS)))
        self.stand_title = QLabel("")
        self.stand = make_table(("stand error", "unit", "session (fused)"))
        # As high as its three rows: the modules' table takes the rest.
        self.stand.setSizeAdjustPolicy(QAbstractScrollArea.AdjustToContents)
        self.stand.setSizePolicy(QSizePolicy.Preferred, QSizePolicy.Maximum)
        self.choice = QComboBox()
        self.choice.currentTextChanged.connect(self._chosen)
        choice_row = QHBoxLayout()
        choice_row.addWidget(QLabel("verdicts and budgets below for module"))
        choice_row.addWidget(self.choice)
        choice_row.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.modules_title)
        layout.addWidget(self.modules, 1)
        layout.addWidget(self.stand_title)
        layout.addWidget(self.stand)
        layout.addLayout(choice_row)

    def show_session(self, calibrated: CalibratedSession, verdicts: dict[str, list[Verdict]]) -> dict[str, str]:
        """Fill both tables; returns each module's overall verdict."""
        overall_by_serial = {serial: overall(vs) for serial, vs in verdicts.items()}
        self.modules.setRowCount(0)
        for serial, vs in verdicts.items():
            by_name = {v.name: v for v in vs}
            shown = [by_name[name] for name in MODULE_COLUMNS]
            colours = {1: STATUS_COLOURS.get(overall_by_serial[serial])}
            colours |= {col: STATUS_COLOURS.get(v.status) for col, v in enumerate(shown, start=2)}
            tooltips = {col: f"{LABELS[v.name]}: U = k·u = {_g(v.expanded)}, required {_g(v.required)} "
                             f"{UNITS[v.name]}: {v.status}" for col, v in enumerate(shown, start=2)}
            set_row(self.modules, (serial, overall_by_serial[serial], *(format_value(v.value, v.sigma) for v in shown)),
                    colours, tooltips)
        passed = sum(1 for v in overall_by_serial.values() if v == RequirementStatus.PASS)
        self.modules_title.setText(f"{len(verdicts)} modules, {passed} pass: estimate ± u per module; green passes "
                                   "and red fails U = k·u ≤ required (hover a cell for U and the requirement)")
        self._show_stand(calibrated)
        self.choice.blockSignals(True)
        self.choice.clear()
        self.choice.addItems(list(calibrated.serials))
        self.choice.blockSignals(False)
        return overall_by_serial

    def _show_stand(self, calibrated: CalibratedSession) -> None:
        stand = calibrated.result.stand
        serials = list(stand.alone)
        self.stand.setColumnCount(3 + len(serials))
        self.stand.setHorizontalHeaderLabels(["stand error", "unit", "session (fused) ± sigma",
                                              *(f"{s} alone" for s in serials)])
        self.stand.setRowCount(0)
        for row in stand_rows(stand):
            set_row(self.stand, (row.label, "arcmin", format_value(row.value, row.sigma),
                                 *(format_value(*row.alone[s]) for s in serials)))
        self.stand_title.setText(f"The stand's errors, shared by the {len(stand.modules)} modules: estimated once "
                                 f"from every module's data ({stand.samples} samples, {stand.duration_s:.1f} s), "
                                 "beside each module's own estimate of them")

    def _chosen(self, serial: str) -> None:
        if serial:
            self.module_chosen.emit(serial)


def _g(x: float | None) -> str:
    return "-" if x is None else f"{x:.3g}"
