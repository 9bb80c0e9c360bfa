"""The results panel: estimates ± u with pass/fail, static vs dynamic side by side, and each
method's uncertainty budget (type A, each type-B source with its sensitivity)."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QSplitter, QTabWidget, QVBoxLayout, QWidget

from triadcal.app.session.comparison import comparison_rows, judge, lever_arm_check
from triadcal.app.session.multi_module import CalibratedSession, module_verdicts
from triadcal.app.session.report_units import LABELS, UNITS, absolute_label, format_value
from triadcal.app.session.verdict_reasons import Reason, ReasonContext, reasons
from triadcal.estimator.methods import METHODS
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.requirements import StandRequirements
from triadcal.estimator.results import CalibrationResult, unit_of
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K
from triadcal.estimator.verdict import overall, rule_text

from .session_results import SessionResultsView
from .table_rows import FAIL, PASS, STATUS_COLOURS, make_table, set_row

FIXED_TABS = 2  # verdicts, side by side; the budgets' tabs follow
BUDGET_NOTE = ("u is the root sum of squares of type A and each type-B source's contribution (its sensitivity "
               "per arcmin in brackets), in the result's units.")


class ResultsPanel(QWidget):
    """Shows one or more CalibrationResults of one module, or a multi-module session (a row per
    module, the stand's errors, one module's verdicts in detail). `verdicts` tells the overall pass/fail."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.summary = QLabel("no results yet")
        self.summary.setWordWrap(True)
        self.estimates = make_table(("method", "parameter", "estimate ± u", "unit", "U = k·u", "required", "verdict",
                                     "why, and the fix"))
        self.comparison_title = QLabel("")
        self.comparison = make_table(("parameter", "unit"))
        self.lever_arm = QLabel("")
        self.lever_arm.setWordWrap(True)
        # One table in view at a time, each with the whole height: the verdicts, the methods side by
        # side, then a tab per method with its uncertainty budget.
        self.views = QTabWidget()
        self.views.addTab(self.estimates, "verdicts")
        side_by_side = QWidget()
        side_layout = QVBoxLayout(side_by_side)
        side_layout.setContentsMargins(0, 0, 0, 0)
        side_layout.addWidget(self.comparison_title)
        side_layout.addWidget(self.comparison, 1)
        side_layout.addWidget(self.lever_arm)
        self.side_by_side = side_by_side
        self.views.addTab(side_by_side, "side by side")
        self.session_view = SessionResultsView()
        self.session_view.module_chosen.connect(self._show_module)
        self.session_view.hide()
        self._session: tuple[CalibratedSession, StandRequirements, float] | None = None
        split = QSplitter(Qt.Vertical)  # a session's rows above one module's detail; the engineer sizes them
        split.addWidget(self.session_view)
        split.addWidget(self.views)
        split.setChildrenCollapsible(False)
        layout = QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(split, 1)
        self.verdicts: dict[str, str] = {}
        self.reasons: dict[str, dict[str, Reason]] = {}  # per method: why each failed parameter failed

    def show_session(self, calibrated: CalibratedSession, requirement: StandRequirements,
                     k: float = DEFAULT_COVERAGE_K) -> None:
        """A row per module and the stand's errors; the first module's verdicts and budget below."""
        self.session_view.show()
        self.verdicts = self.session_view.show_session(calibrated, module_verdicts(calibrated, requirement, k))
        self._session = (calibrated, requirement, k)
        self._show_module(calibrated.serials[0])

    def _show_module(self, serial: str) -> None:
        if self._session is None:
            return
        calibrated, requirement, k = self._session
        self._show_methods({"dynamic": calibrated.module_result(serial)}, calibrated.nominal(serial), requirement,
                           None, k, f"module {serial}, ")

    def show_results(self, results: dict[str, CalibrationResult], nominal: Nominal, requirement: StandRequirements,
                     known_dR_mm=None, k: float = DEFAULT_COVERAGE_K, context: ReasonContext | None = None) -> None:
        """One module's results (a session's view hidden); `context` explains the failed verdicts."""
        self.session_view.hide()
        self._session = None
        self.verdicts = self._show_methods(results, nominal, requirement, known_dR_mm, k,
                                           context=context or ReasonContext())

    def _show_methods(self, results: dict[str, CalibrationResult], nominal: Nominal, requirement: StandRequirements,
                      known_dR_mm, k: float, prefix: str = "",
                      context: ReasonContext | None = None) -> dict[str, str]:
        """The verdicts table, the comparison and the budgets; returns each method's overall verdict."""
        self.estimates.setRowCount(0)
        verdict_of: dict[str, str] = {}
        self.reasons = {}
        measured = [m for m in METHODS if m in results and not METHODS[m].truth]
        for method in measured:
            verdicts = judge(results[method], nominal, requirement, k)
            verdict_of[method] = overall(verdicts)
            why = self.reasons[method] = reasons(method, verdicts, results[method], context or ReasonContext())
            for v in verdicts:
                set_row(self.estimates, (method, LABELS[v.name], format_value(v.value, v.sigma), UNITS[v.name],
                                         "-" if v.expanded is None else f"{v.expanded:.3g}",
                                         "-" if v.required is None else f"{v.required:.3g}", v.status,
                                         why[v.name].text if v.name in why else ""),
                        {6: STATUS_COLOURS.get(v.status)}, {7: why[v.name].text} if v.name in why else None)
        parts = [f"{prefix}{m}: {verdict}" for m, verdict in verdict_of.items()]
        self.summary.setText(
            f"Requirement for a {requirement.accuracy_class_mg:g} mg triad, ±{requirement.range_g:g} g: "
            f"dW0 {requirement.dW0_mg:.2g} mg, dK {requirement.dK_percent:.2g} %, angles "
            f"{requirement.dalpha_arcmin:.2g}', dR {requirement.dR_mm:.2g} mm at a peak rate of "
            f"{requirement.peak_rate_deg_s:.3g} deg/s; {rule_text(k)}, u the combined standard uncertainty "
            "(type A and B).   " + ("   ".join(parts) if parts else "no results yet"))
        self._show_comparison(results)
        self._show_budgets({m: results[m] for m in measured}, nominal.output_unit)
        self.lever_arm.setText("")
        lever_arm = next((m for m in measured if METHODS[m].estimates_lever_arm), None)
        if lever_arm is not None and known_dR_mm is not None:
            check = lever_arm_check(results[lever_arm], known_dR_mm, requirement.dR_mm)
            if check is not None:
                self.lever_arm.setText(check.text())
                self.lever_arm.setStyleSheet(f"color: {(PASS if check.passed else FAIL).name()}")
        return verdict_of

    def _show_comparison(self, results: dict[str, CalibrationResult]) -> None:
        # in the stand's frame: the scalar method's angles are in a convention of its own
        methods = tuple(m for m in METHODS if m in results and METHODS[m].sees_orientation)
        self.views.setTabVisible(self.views.indexOf(self.side_by_side), len(methods) >= 2)
        if len(methods) < 2:
            return
        measured = [m for m in methods if not METHODS[m].truth]
        truth = next((m for m in methods if METHODS[m].truth), None)
        # each static column's difference from the last measured one (the dynamic, when it ran)
        pairs = [(measured[-1], m) for m in measured[:-1]]
        headers = ["parameter", "unit", *methods]
        headers += [f"{a} - {b}" for a, b in pairs]
        if truth is not None:
            headers += [f"{m} - {truth}" for m in measured]
        self.comparison.setColumnCount(len(headers))
        self.comparison.setHorizontalHeaderLabels(headers)
        self.comparison.setRowCount(0)
        self.comparison_title.setText("Side by side (seed Table 5 form)" + (" and against the truth"
                                                                             if truth is not None else ""))
        for row in comparison_rows(results, methods):
            cells = [row.label, row.unit]
            for m in methods:
                cells.append(format_value(row.values[m], row.sigmas[m] if m != truth else None, 2)
                             if row.values[m] is not None else "-")
            for a, b in pairs:
                va, vb = row.values[a], row.values[b]
                cells.append("-" if va is None or vb is None else f"{va - vb:+.2f}")
            if truth is not None:
                true = row.values[truth]
                cells += ["-" if row.values[m] is None or true is None else f"{row.values[m] - true:+.2f}"
                          for m in measured]
            set_row(self.comparison, cells)

    def _show_budgets(self, results: dict[str, CalibrationResult], output_unit: str) -> None:
        while self.views.count() > FIXED_TABS:
            page = self.views.widget(FIXED_TABS)
            self.views.removeTab(FIXED_TABS)
            page.deleteLater()
        for method, result in results.items():
            budget = result.uncertainty_budget
            if budget is None:
                continue   # a result written before budgets were kept
            rows = budget.rows({name: unit_of(name, output_unit) for name in budget.parameters})
            table = make_table(rows[0])
            for name, cells in zip(budget.parameters, rows[1:]):
                set_row(table, [absolute_label(name), *cells[1:]], tooltips={0: name})
            note = QLabel(BUDGET_NOTE + (f" {budget.note}" if budget.note else ""))
            note.setWordWrap(True)
            page = QWidget()
            page_layout = QVBoxLayout(page)
            page_layout.setContentsMargins(0, 0, 0, 0)
            page_layout.addWidget(table, 1)
            page_layout.addWidget(note)
            self.views.addTab(page, f"u budget: {method}")
