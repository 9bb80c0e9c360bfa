"""Step 5: choose the procedures and their plans; predicted accuracy; the stand's limits.

The dynamic method runs either the seed's law (eq. 9) as set here or the shortest plan
for this accuracy (app.session.planning: the Cramér-Rao planner's search, run in a worker);
the table shows both side by side, and the chosen one is what the run step executes.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QButtonGroup,
    QCheckBox,
    QComboBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QProgressBar,
    QPushButton,
    QRadioButton,
    QTableWidget,
    QTableWidgetItem,
)

from triadcal.app.session.planning import (
    MAX_OSCILLATION_S,
    MAX_SEARCH_OSCILLATION_S,
    PROPOSAL_MARGIN,
    PlanComparison,
    describe_law,
    proposed_oscillation,
    readable_requirement,
)
from triadcal.app.session.report_units import DISPLAYED, LABELS, UNITS
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.plan_optimise import PlanResult
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan

from .common import StepPage, spin

FAIL_COLOUR = QColor("#b00020")


class ProceduresPage(StepPage):
    # The search's size: about 20 s on this machine at 1 kHz (tests make it smaller).
    search_iterations = 20
    search_population = 10

    def __init__(self, controller):
        super().__init__(controller, "5. Choose procedures", (
            "Choose the static method, the dynamic method or both (both: the results step shows them side by side). "
            "The dynamic method runs the seed's law as set here (Cut the seed's law: the shortest oscillation that "
            "meets the requirement) or the shortest plan for this accuracy (Find the shortest plan: the planner "
            "searches the motions within the stand's limits that meet the requirement with U = k x bound, k the "
            "session's coverage factor). "
            "Press Check plans: the stand's limits are checked and both plans' accuracies are predicted "
            "(Cramér-Rao bound) against the requirement."))
        self.static = QCheckBox("static (standard) method")
        self.static.setChecked(True)
        self.positions = QComboBox()
        self.positions.addItems(["6", "12", "24"])
        self.positions.setCurrentText("12")
        self.dwell = spin(60.0, 8.0, 600.0, 1, "s")  # the dwell finder keeps >= 5 s after 1 s settling
        self.move = spin(6.0, 1.0, 60.0, 1, "s")
        self.dynamic = QCheckBox("dynamic method")
        self.dynamic.setChecked(True)
        self.use_seed = QRadioButton("seed's law (eq. 9: A1 = 360 deg, T1 = 30 s, A2 = 90 deg, T2 = 12 s)")
        self.use_seed.setChecked(True)
        self.use_shortest = QRadioButton("shortest plan for this accuracy")
        self.use_shortest.setEnabled(False)  # until one is found
        self.plan_group = QButtonGroup(self)
        self.plan_group.addButton(self.use_seed)
        self.plan_group.addButton(self.use_shortest)
        self.still = spin(10.0, 2.0, 120.0, 1, "s")
        self.oscillation = spin(90.0, 10.0, 1200.0, 1, "s")
        self.oscillation_note = QLabel("")
        self.oscillation_note.setWordWrap(True)
        self.oscillation_note.setStyleSheet("color: #444")
        self._proposed = False  # the first check proposed the oscillation that meets the requirement
        self._oscillation_set = False  # by the engineer (or Cut): the check proposes none then
        self._setting_oscillation = False
        self.shortest_label = QLabel("not searched yet")
        self.shortest_label.setWordWrap(True)
        static_box = QGroupBox()
        f1 = QFormLayout(static_box)
        f1.addRow(self.static)
        f1.addRow("positions", self.positions)
        f1.addRow("dwell per position", self.dwell)
        f1.addRow("move between positions", self.move)
        dynamic_box = QGroupBox()
        f2 = QFormLayout(dynamic_box)
        f2.addRow(self.dynamic)
        f2.addRow(self.use_seed)
        f2.addRow("regime I, still", self.still)
        f2.addRow("regime II, oscillation", self.oscillation)
        f2.addRow(self.oscillation_note)
        f2.addRow(self.use_shortest)
        f2.addRow(self.shortest_label)
        boxes = QHBoxLayout()
        boxes.addWidget(static_box, 2)
        boxes.addWidget(dynamic_box, 3)
        self.check_button = QPushButton("Check plans")
        self.check_button.clicked.connect(self._check_plans)
        self.cut_button = QPushButton("Cut the seed's law")
        self.cut_button.clicked.connect(self._cut_seed_law)
        self.search_button = QPushButton("Find the shortest plan")
        self.search_button.clicked.connect(self._search_shortest)
        # The search takes tens of seconds: its progress and a way out, shown while it runs.
        self.search_progress = QProgressBar()
        self.search_progress.setFormat("searching the motions within the stand's limits: %p %")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("stop the search; the plans stay as they were")
        self.cancel_button.clicked.connect(self.controller.abort)
        controller.progress.connect(self._show_search_progress)
        self._show_searching(False)
        self.table = QTableWidget(0, 5)
        self.table.setHorizontalHeaderLabels(("", "unit", "required (U = k·bound)", "seed's law", "shortest plan"))
        self.table.verticalHeader().setVisible(False)
        self.table.setTabKeyNavigation(False)  # read only: one Tab stop, not one per cell
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.Stretch)
        for column in (0, 1):
            header.setSectionResizeMode(column, QHeaderView.ResizeToContents)
        self.checked = False
        self.comparison: PlanComparison | None = None
        layout = self.body()
        layout.addLayout(boxes)
        row = QHBoxLayout()
        row.addWidget(self.check_button)
        row.addWidget(self.cut_button)
        row.addWidget(self.search_button)
        row.addStretch(1)
        layout.addLayout(row)
        searching = QHBoxLayout()  # a row of its own: the wizard's column is narrow
        searching.addWidget(self.search_progress, 1)
        searching.addWidget(self.cancel_button)
        layout.addLayout(searching)
        layout.addWidget(self.table, 1)
        layout.addWidget(self.check)
        for w in (self.static, self.dynamic, self.use_seed):
            w.toggled.connect(self._changed)
        for w in (self.still, self.oscillation):  # the seed's law's own settings
            self.use_seed.toggled.connect(w.setEnabled)
        for w in (self.dwell, self.move, self.still, self.oscillation):
            w.valueChanged.connect(self._changed)
        self.oscillation.valueChanged.connect(self._oscillation_edited)
        self.positions.currentTextChanged.connect(self._changed)

    def _oscillation_edited(self, _value: float) -> None:
        if not self._setting_oscillation:
            self._oscillation_set = True
            self.oscillation_note.setText("")

    def _set_oscillation(self, seconds: float) -> None:
        self._setting_oscillation = True
        try:
            self.oscillation.setValue(seconds)
        finally:
            self._setting_oscillation = False

    def _changed(self, *_args) -> None:
        self.checked = False
        self.set_check("press Check plans", None)

    def seed_law(self) -> HarmonicLaw:
        return HarmonicLaw(still_s=self.still.value(), oscillation_s=self.oscillation.value())

    def shortest_plan(self) -> PlanResult | None:
        return self.comparison.shortest if self.comparison is not None else None

    def plans(self) -> tuple[StaticPlan | None, HarmonicLaw | None]:
        static = (StaticPlan.standard(int(self.positions.currentText()), self.dwell.value(), self.move.value())
                  if self.static.isChecked() else None)
        dynamic = None
        if self.dynamic.isChecked():
            shortest = self.shortest_plan()
            dynamic = shortest.law if self.use_shortest.isChecked() and shortest is not None else self.seed_law()
        return static, dynamic

    def dynamic_plan_name(self) -> str:
        shortest = self.use_shortest.isChecked() and self.shortest_plan() is not None
        return "shortest plan for this accuracy" if shortest else "seed's law"

    def methods(self) -> tuple[str, ...]:
        return tuple(m for m, box in (("static", self.static), ("dynamic", self.dynamic)) if box.isChecked())

    def _limits(self) -> StandLimits | None:
        devices = self.devices()
        return None if devices is None else devices.limits

    def _check_plans(self) -> None:
        static, dynamic = self.plans()
        if static is None and dynamic is None:
            self.set_check("choose at least one procedure", False)
            return
        limits = self._limits()
        if limits is None:
            return
        problems = [f"{name}: {p}" for name, plan in (("static", static), ("dynamic", dynamic)) if plan is not None
                    for p in limits.violations(plan)]
        if problems:
            self.set_check("; ".join(problems), False)
            return
        self.controller.settings.static_plan, self.controller.settings.dynamic_law = static, dynamic
        seed_law, shortest = self.seed_law(), self.shortest_plan()
        # Out of the box the dynamic run is planned to meet the requirement: the first check cuts or
        # lengthens the seed's law to the oscillation the bound needs here, unless the engineer set one.
        propose = dynamic is not None and not self._oscillation_set and not self._proposed
        self.run_job("prediction", "plan_check",
                     (replace(self.controller.settings), seed_law if dynamic is not None else None, shortest,
                      self.controller.noise_mg, propose),
                     lambda out: self._take_prediction(propose, *out))

    def _take_prediction(self, proposed: bool, needed_s: float | None, comparison: PlanComparison | None) -> None:
        if proposed:
            self._proposed = True
            k = self.controller.settings.coverage_k
            if needed_s is None:
                self.oscillation_note.setText(f"no oscillation up to {MAX_OSCILLATION_S:.0f} s meets the requirement "
                                              f"at k = {k:g} at this noise: the oscillation is as set")
            else:
                self._set_oscillation(proposed_oscillation(needed_s))
                self.controller.settings.dynamic_law = self.plans()[1]
                self.oscillation_note.setText(
                    f"proposed: the requirement is met at k = {k:g} after {needed_s:.0f} s of oscillation at this "
                    f"noise and rate (Cramér–Rao bound), +{PROPOSAL_MARGIN - 1:.0%} margin; the seed's own law "
                    "oscillates 90 s. Set it yourself to run another.")
        self._show_prediction(comparison)

    def _cut_seed_law(self) -> None:
        if self.devices() is None:
            return
        law = HarmonicLaw(still_s=self.still.value())
        self.run_job("shortest oscillation", "plan_oscillation",
                     (replace(self.controller.settings), law, self.controller.noise_mg), self._take_cut)

    def _take_cut(self, seconds: float | None) -> None:
        self.use_seed.setChecked(True)
        if seconds is None:
            self.set_check(f"no oscillation up to {MAX_OSCILLATION_S:.0f} s meets the requirement at this noise "
                           "and rate: the longest is kept", False)
            self.oscillation.setValue(MAX_OSCILLATION_S)
            return
        self.oscillation.setValue(max(self.oscillation.minimum(), float(np.ceil(seconds))))
        self.set_check(f"the requirement is met after {seconds:.1f} s of oscillation: now press Check plans", None)

    def _search_shortest(self) -> None:
        if self.devices() is None:
            return
        self.checked = False
        args = (replace(self.controller.settings), self.seed_law(), self.controller.noise_mg, self.search_iterations,
                self.search_population)
        if self.run_job("shortest plan", "plan_search", args, self._take_shortest, self._search_ended):
            self._show_searching(True)

    def _show_searching(self, searching: bool) -> None:
        self.search_progress.reset()
        self.search_progress.setVisible(searching)
        self.cancel_button.setVisible(searching)
        self.search_button.setEnabled(not searching)

    def _show_search_progress(self, what: str, step: float, steps: float, _unit: str) -> None:
        if what != "shortest plan":
            return  # another job's
        self.search_progress.setRange(0, int(steps))
        self.search_progress.setValue(int(step))

    def _search_ended(self, ok: bool, message: str) -> None:
        self._show_searching(False)
        if not ok and message == "aborted":
            self.set_check("search cancelled: the plans are as they were", None)

    def _take_shortest(self, comparison: PlanComparison) -> None:
        self.comparison = comparison
        best = comparison.shortest
        self.use_shortest.setEnabled(True)
        self.use_shortest.setChecked(True)
        k = self.controller.settings.coverage_k
        verdict = (f"meets {readable_requirement(comparison.shortest_requirement)} at k = {k:g}" if best.met else
                   f"best reachable: {LABELS.get(best.binding, best.binding)} at {best.ratios[best.binding]:.2f} x "
                   "its limit")
        self.shortest_label.setText(f"{describe_law(best.law)}; {verdict}")
        self._fill_table(comparison)
        self.checked = False
        found = ("shortest plan found" if best.met else
                 f"no motion within the stand's limits meets the requirement in {MAX_SEARCH_OSCILLATION_S:.0f} s of "
                 "oscillation; the best reachable")
        self.set_check(f"{found}: {best.law.duration_s:.1f} s against the seed's law's "
                       f"{comparison.seed.law.duration_s:.1f} s; now press Check plans", None if best.met else False)

    def _show_prediction(self, comparison: PlanComparison | None) -> None:
        self.comparison = comparison if comparison is not None else self.comparison
        self._fill_table(comparison)
        static, dynamic = self.plans()
        parts = [f"{name}: {plan.duration_s:.0f} s" for name, plan in (("static", static), ("dynamic", dynamic))
                 if plan is not None]
        text = "plans within the stand's limits; durations " + ", ".join(parts)
        chosen = None if comparison is None else (
            comparison.shortest if self.use_shortest.isChecked() and comparison.shortest else comparison.seed)
        failing = [] if chosen is None else self._failing(chosen)
        if failing:
            text += ("; predicted above the requirement: " + ", ".join(failing) + ". The dynamic run will fail "
                     "them: Cut the seed's law finds the oscillation that meets them")
        if comparison is not None and comparison.dropped:
            k = self.controller.settings.coverage_k
            text += (f"; the shortest-plan search leaves dK out at k = {k:g}: no motion of "
                     f"{MAX_SEARCH_OSCILLATION_S:.0f} s or less reaches it at this noise")
        self.checked = True
        self.set_check(text, not failing, warning=bool(failing))

    def _failing(self, plan: PlanResult) -> list[str]:
        """The results step's rule: U = k x bound within the requirement."""
        requirement, k = self.controller.settings.requirement(), self.controller.settings.coverage_k
        out = []
        for name in DISPLAYED:
            limit = requirement.required(name)
            if limit is not None and name in plan.bound.names:
                value = plan.bound.deviation_sigma(name)
                if value is None or k * value > limit:
                    out.append(LABELS[name])
        return out

    def _fill_table(self, comparison: PlanComparison | None) -> None:
        """Both plans side by side: durations, peaks, the verdict, then every parameter's U = k x bound."""
        self.table.setRowCount(0)
        if comparison is None:
            return
        plans = (comparison.seed, comparison.shortest)

        def add(cells, fails=(False, False), tip=""):
            row = self.table.rowCount()
            self.table.insertRow(row)
            for col, cell in enumerate(cells):
                item = QTableWidgetItem(cell)
                item.setToolTip(tip)
                if col >= 3 and fails[col - 3]:
                    item.setForeground(FAIL_COLOUR)
                self.table.setItem(row, col, item)

        def each(fn):
            return tuple("-" if p is None else fn(p) for p in plans)

        add(("duration: still + oscillation", "s", "",
             *each(lambda p: f"{p.law.still_s:.1f} + {p.law.oscillation_s:.1f} = {p.law.duration_s:.1f}")))
        add(("peak rate", "deg/s", "", *each(lambda p: f"{np.degrees(p.peak_rate_rad_s):.1f}")))
        add(("peak acceleration", "deg/s^2", "", *each(lambda p: f"{np.degrees(p.peak_acc_rad_s2):.1f}")))
        without = "".join(f" without d{group}" for group in comparison.dropped)  # the search's, not the seed's
        k = self.controller.settings.coverage_k
        add((f"requirement at k = {k:g}", "", "",
             *each(lambda p: ("met" if p.met else "not met") + (without if p is comparison.shortest else ""))),
            tuple(p is not None and not p.met for p in plans),
            tip=f"seed's law: {readable_requirement(comparison.seed_requirement)}; shortest plan: "
                f"{readable_requirement(comparison.shortest_requirement) if comparison.shortest_requirement else '-'} "
                "(dR's requirement follows each plan's peak rate, seed eq. 8)")
        add(("binding", "", "", *each(lambda p: f"{LABELS.get(p.binding, p.binding)} "
                                                f"({p.ratios[p.binding]:.2f} of its limit)")))
        requirement = self.controller.settings.requirement()
        for name in DISPLAYED:
            limit = requirement.required(name)
            if limit is None and name not in comparison.seed.bound.names:
                continue

            def sigma(p, name=name):
                value = p.bound.deviation_sigma(name) if name in p.bound.names else None
                return "not observable" if value is None else f"{k * value:.3g}"
            fails = tuple(p is not None and p.ratios.get(name, 0.0) > 1.0 for p in plans)
            add((LABELS[name], UNITS[name], "-" if limit is None else f"{limit:.3g}", *each(sigma)),
                fails)

    def is_done(self) -> bool:
        return self.checked

    def validatePage(self) -> bool:
        settings = self.controller.settings
        settings.static_plan, settings.dynamic_law = self.plans()
        settings.dynamic_plan_name = self.dynamic_plan_name()
        return True
