"""The results panel: estimates ± u with pass/fail, static vs dynamic side by side, and each
method's uncertainty budget (type A, each type-B source with its sensitivity)."""
from __future__ import annotations

from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import (
    QAbstractScrollArea,
    QHeaderView,
    QLabel,
    QSizePolicy,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from triadcal.app.session.comparison import comparison_rows, judge, lever_arm_check
from triadcal.app.session.report_units import LABELS, UNITS, format_value
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.requirements import RequirementStatus, StandRequirements
from triadcal.estimator.results import CalibrationResult, unit_of
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K
from triadcal.estimator.verdict import overall, rule_text

PASS, FAIL = QColor("#1b7f3b"), QColor("#b00020")
# "static corrected": the static run corrected by the dynamic run's levelling (both ran in the session)
METHOD_ORDER = ("static", "static corrected", "scalar", "dynamic", "truth")
BUDGET_NOTE = ("u is the root sum of squares of type A and each type-B source's contribution (its sensitivity "
               "per arcmin in brackets), in the result's units.")


def _table(headers) -> QTableWidget:
    table = QTableWidget(0, len(headers))
    table.setHorizontalHeaderLabels(headers)
    table.verticalHeader().setVisible(False)
    table.setEditTriggers(QTableWidget.NoEditTriggers)
    table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeToContents)
    table.horizontalHeader().setStretchLastSection(True)
    table.setAlternatingRowColors(True)
    return table


def _set_row(table: QTableWidget, cells, colour: QColor | None = None, colour_column: int | None = None) -> None:
    row = table.rowCount()
    table.insertRow(row)
    for col, text in enumerate(cells):
        item = QTableWidgetItem(text)
        if colour is not None and col == colour_column:
            item.setForeground(QBrush(colour))
        table.setItem(row, col, item)


class ResultsPanel(QWidget):
    """Shows one or more CalibrationResults. `verdict` tells the overall pass/fail."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.summary = QLabel("no results yet")
        self.summary.setWordWrap(True)
        self.estimates = _table(("method", "parameter", "estimate ± u", "unit", "U = k·u", "required", "verdict"))
        self.comparison_title = QLabel("")
        self.comparison = _table(("parameter", "unit"))
        # As high as its rows, no higher: the estimates table above takes the rest.
        self.comparison.setSizeAdjustPolicy(QAbstractScrollArea.AdjustToContents)
        self.comparison.setSizePolicy(QSizePolicy.Preferred, QSizePolicy.Maximum)
        self.lever_arm = QLabel("")
        self.lever_arm.setWordWrap(True)
        # The verdicts, then a tab per method with its uncertainty budget
        self.views = QTabWidget()
        self.views.addTab(self.estimates, "verdicts")
        layout = QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(self.views, 3)
        layout.addWidget(self.comparison_title)
        layout.addWidget(self.comparison)
        layout.addWidget(self.lever_arm)
        self.verdicts: dict[str, str] = {}

    def show_results(self, results: dict[str, CalibrationResult], nominal: Nominal, requirement: StandRequirements,
                     known_dR_mm=None, k: float = DEFAULT_COVERAGE_K) -> None:
        self.estimates.setRowCount(0)
        self.verdicts = {}
        measured = [m for m in METHOD_ORDER if m in results and m != "truth"]
        for method in measured:
            verdicts = judge(results[method], nominal, requirement, k)
            self.verdicts[method] = overall(verdicts)
            for v in verdicts:
                colour = {RequirementStatus.PASS: PASS, RequirementStatus.FAIL: FAIL,
                          RequirementStatus.NOT_OBSERVABLE: FAIL}.get(v.status)
                _set_row(self.estimates, (method, LABELS[v.name], format_value(v.value, v.sigma), UNITS[v.name],
                                          "-" if v.expanded is None else f"{v.expanded:.3g}",
                                          "-" if v.required is None else f"{v.required:.3g}", v.status), colour, 6)
        parts = [f"{m}: {verdict}" for m, verdict in self.verdicts.items()]
        self.summary.setText(
            f"Requirement for a {requirement.accuracy_class_mg:g} mg triad, ±{requirement.range_g:g} g: "
            f"dW0 {requirement.dW0_mg:.2g} mg, dK {requirement.dK_percent:.2g} %, angles "
            f"{requirement.dalpha_arcmin:.2g}', dR {requirement.dR_mm:.2g} mm at a peak rate of "
            f"{requirement.peak_rate_deg_s:.3g} deg/s; {rule_text(k)}, u the combined standard uncertainty "
            "(type A and B).   " + ("   ".join(parts) if parts else "no results yet"))
        self._show_comparison(results)
        self._show_budgets({m: results[m] for m in measured}, nominal.output_unit)
        self.lever_arm.setText("")
        if "dynamic" in results and known_dR_mm is not None:
            check = lever_arm_check(results["dynamic"], known_dR_mm, requirement.dR_mm)
            if check is not None:
                self.lever_arm.setText(check.text())
                self.lever_arm.setStyleSheet(f"color: {(PASS if check.passed else FAIL).name()}")

    def _show_comparison(self, results: dict[str, CalibrationResult]) -> None:
        methods = tuple(m for m in ("static", "static corrected", "dynamic", "truth") if m in results)
        self.comparison.setVisible(len(methods) >= 2)
        self.comparison_title.setVisible(len(methods) >= 2)
        if len(methods) < 2:
            return
        measured = [m for m in methods if m != "truth"]
        # each static column's difference from the last measured one (the dynamic, when it ran)
        pairs = [(measured[-1], m) for m in measured[:-1]]
        headers = ["parameter", "unit", *methods]
        headers += [f"{a} - {b}" for a, b in pairs]
        if "truth" in methods:
            headers += [f"{m} - truth" for m in measured]
        self.comparison.setColumnCount(len(headers))
        self.comparison.setHorizontalHeaderLabels(headers)
        self.comparison.setRowCount(0)
        self.comparison_title.setText("Side by side (seed Table 5 form)" + (" and against the truth"
                                                                             if "truth" in methods else ""))
        for row in comparison_rows(results, methods):
            cells = [row.label, row.unit]
            for m in methods:
                cells.append(format_value(row.values[m], row.sigmas[m] if m != "truth" else None, 2)
                             if row.values[m] is not None else "-")
            for a, b in pairs:
                va, vb = row.values[a], row.values[b]
                cells.append("-" if va is None or vb is None else f"{va - vb:+.2f}")
            if "truth" in methods:
                truth = row.values["truth"]
                cells += ["-" if row.values[m] is None or truth is None else f"{row.values[m] - truth:+.2f}"
                          for m in measured]
            _set_row(self.comparison, cells)

    def _show_budgets(self, results: dict[str, CalibrationResult], output_unit: str) -> None:
        while self.views.count() > 1:
            page = self.views.widget(1)
            self.views.removeTab(1)
            page.deleteLater()
        for method, result in results.items():
            budget = result.uncertainty_budget
            if budget is None:
                continue   # a result written before budgets were kept
            rows = budget.rows({name: unit_of(name, output_unit) for name in budget.parameters})
            table = _table(rows[0])
            for cells in rows[1:]:
                _set_row(table, cells)
            note = QLabel(BUDGET_NOTE + (f" {budget.note}" if budget.note else ""))
            note.setWordWrap(True)
            page = QWidget()
            page_layout = QVBoxLayout(page)
            page_layout.setContentsMargins(0, 0, 0, 0)
            page_layout.addWidget(table)
            page_layout.addWidget(note)
            self.views.addTab(page, f"u budget: {method}")
