"""Step 5: choose the procedures and their plans; predicted accuracy; the stand's limits."""
from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import (QCheckBox, QComboBox, QFormLayout, QGroupBox, QHBoxLayout, QHeaderView, QPushButton,
                               QTableWidget, QTableWidgetItem)

from estimator.crlb import cramer_rao
from estimator.plan_optimise import parse_requirements, time_to_meet
from estimator.model import TriadParams
from estimator.simulate import Imperfections, SimulationConfig, Truth
from estimator.trajectory import HarmonicLaw, StaticPlan

from ..comparison import requirement_for
from ..presentation import DISPLAYED, LABELS, UNITS
from .common import StepPage, spin


MAX_OSCILLATION_S = 600.0


def planning_config(settings, law: HarmonicLaw, sample_rate_hz: float, noise_mg: float) -> SimulationConfig:
    """This module (nominal truth) on this law at the measured rate and noise: what the planner bounds."""
    return SimulationConfig(Truth(TriadParams.ideal(settings.K_nominal, settings.W0_nominal)), law,
                              sample_rate_hz=sample_rate_hz,
                              R_nominal_m=tuple(r / 1e3 for r in settings.R_nominal_mm),
                              K_nominal=settings.K_nominal, W0_nominal=settings.W0_nominal,
                              imperfections=Imperfections(noise_mg=noise_mg),
                            with_level_check=settings.level_check is not None)


def _level_sigma(settings) -> float | None:
    return settings.level_check.sigma_arcmin if settings.level_check is not None else None


def predicted_dynamic_accuracy(settings, law: HarmonicLaw, sample_rate_hz: float, noise_mg: float) -> dict:
    """The Cramér-Rao bound of the dynamic law for this module, in report units with K in %
    and W0 in mg."""
    bound = cramer_rao(planning_config(settings, law, sample_rate_hz, noise_mg),
                       level_sigma_arcmin=_level_sigma(settings))
    return {name: bound.deviation_sigma(name) for name in bound.names}


def shortest_oscillation(settings, law: HarmonicLaw, sample_rate_hz: float, noise_mg: float) -> float | None:
    """The shortest oscillation of this law whose bound meets the requirement at 1 sigma
    (the results step's pass rule); None when MAX_OSCILLATION_S is not enough."""
    r = settings.requirement()
    wanted = parse_requirements(f"W0={r.dW0_mg:.6g}mg,K={r.dK_percent:.6g}%,angles={r.dalpha_arcmin:.6g}arcmin,"
                                f"dR={r.dR_mm:.6g}mm")
    seconds, _ = time_to_meet(planning_config(settings, law, sample_rate_hz, noise_mg), wanted, 1.0,
                              max_oscillation_s=MAX_OSCILLATION_S, level_sigma_arcmin=_level_sigma(settings))
    return seconds


class ProceduresPage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "5. Choose procedures", (
            "Choose the static method, the dynamic method or both (both: the results step shows them side by side). "
            "Set their plans (Shortest oscillation asks the planner for the shortest regime II that meets the "
            "requirement), then press Check plans: the stand's limits are checked and the dynamic method's "
            "accuracy is predicted (Cramér-Rao bound) against the requirement."))
        self.static = QCheckBox("static (standard) method")
        self.static.setChecked(True)
        self.positions = QComboBox()
        self.positions.addItems(["6", "12", "24"])
        self.positions.setCurrentText("12")
        self.dwell = spin(60.0, 8.0, 600.0, 1, "s")  # the dwell finder keeps >= 5 s after 1 s settling
        self.move = spin(6.0, 1.0, 60.0, 1, "s")
        self.dynamic = QCheckBox("dynamic method (seed eq. 9: A1 = 360 deg, T1 = 30 s, A2 = 90 deg, T2 = 12 s)")
        self.dynamic.setChecked(True)
        self.still = spin(10.0, 2.0, 120.0, 1, "s")
        self.oscillation = spin(90.0, 10.0, 1200.0, 1, "s")
        static_box = QGroupBox()
        f1 = QFormLayout(static_box)
        f1.addRow(self.static)
        f1.addRow("positions", self.positions)
        f1.addRow("dwell per position", self.dwell)
        f1.addRow("move between positions", self.move)
        dynamic_box = QGroupBox()
        f2 = QFormLayout(dynamic_box)
        f2.addRow(self.dynamic)
        f2.addRow("regime I, still", self.still)
        f2.addRow("regime II, oscillation", self.oscillation)
        boxes = QHBoxLayout()
        boxes.addWidget(static_box)
        boxes.addWidget(dynamic_box)
        self.check_button = QPushButton("Check plans")
        self.check_button.clicked.connect(self._check_plans)
        self.shortest_button = QPushButton("Shortest oscillation for the requirement")
        self.shortest_button.clicked.connect(self._find_shortest)
        self.table = QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(("parameter", "unit", "required 1-sigma", "predicted 1-sigma (dynamic)"))
        self.table.verticalHeader().setVisible(False)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.Stretch)
        self.checked = False
        layout = self.body()
        layout.addLayout(boxes)
        row = QHBoxLayout()
        row.addWidget(self.check_button)
        row.addWidget(self.shortest_button)
        row.addStretch(1)
        layout.addLayout(row)
        layout.addWidget(self.table, 1)
        layout.addWidget(self.check)
        for w in (self.static, self.dynamic):
            w.toggled.connect(self._changed)
        for w in (self.dwell, self.move, self.still, self.oscillation):
            w.valueChanged.connect(self._changed)
        self.positions.currentTextChanged.connect(self._changed)

    def _changed(self, *_args) -> None:
        self.checked = False
        self.set_check("press Check plans", None)

    def plans(self) -> tuple[StaticPlan | None, HarmonicLaw | None]:
        static = (StaticPlan.standard(int(self.positions.currentText()), self.dwell.value(), self.move.value())
                  if self.static.isChecked() else None)
        dynamic = (HarmonicLaw(still_s=self.still.value(), oscillation_s=self.oscillation.value())
                   if self.dynamic.isChecked() else None)
        return static, dynamic

    def methods(self) -> tuple[str, ...]:
        return tuple(m for m, box in (("static", self.static), ("dynamic", self.dynamic)) if box.isChecked())

    def _check_plans(self) -> None:
        static, dynamic = self.plans()
        if static is None and dynamic is None:
            self.set_check("choose at least one procedure", False)
            return
        devices, settings = self.devices(), self.controller.settings
        if devices is None:
            return
        limits = devices.stand.limits
        problems = [f"{name}: {p}" for name, plan in (("static", static), ("dynamic", dynamic)) if plan is not None
                    for p in limits.violations(plan)]
        if problems:
            self.set_check("; ".join(problems), False)
            return
        settings.static_plan, settings.dynamic_law = static, dynamic
        rate = devices.module.sample_rate_hz
        noise_mg = self._measured_noise_mg()

        def job(listener):
            return predicted_dynamic_accuracy(settings, dynamic, rate, noise_mg) if dynamic is not None else {}

        self.run_job("prediction", job, self._show_prediction)

    def _find_shortest(self) -> None:
        if self.devices() is None:
            return
        settings, rate = self.controller.settings, self.controller.devices.module.sample_rate_hz
        law, noise_mg = HarmonicLaw(still_s=self.still.value()), self._measured_noise_mg()
        self.run_job("shortest plan", lambda listener: shortest_oscillation(settings, law, rate, noise_mg),
                     self._take_shortest)

    def _take_shortest(self, seconds: float | None) -> None:
        if seconds is None:
            self.set_check(f"no oscillation up to {MAX_OSCILLATION_S:.0f} s meets the requirement at this noise "
                           "and rate: the longest is kept", False)
            self.oscillation.setValue(MAX_OSCILLATION_S)
            return
        self.oscillation.setValue(max(self.oscillation.minimum(), float(np.ceil(seconds))))
        self.set_check(f"the requirement is met after {seconds:.1f} s of oscillation: now press Check plans", None)

    def _measured_noise_mg(self) -> float:
        check = getattr(self.wizard().page_by_name("connect"), "result", None)
        return float(np.mean(check.noise_mg)) if check is not None else 15.0

    def _show_prediction(self, predicted: dict) -> None:
        requirement = self.controller.settings.requirement()
        self.table.setRowCount(0)
        failing = []
        for name in DISPLAYED:
            limit = requirement_for(name, requirement)
            if limit is None and name not in predicted:
                continue
            value = predicted.get(name)
            row = self.table.rowCount()
            self.table.insertRow(row)
            text = "-" if name not in predicted else ("not observable" if value is None else f"{value:.3g}")
            for col, cell in enumerate((LABELS[name], UNITS[name], "-" if limit is None else f"{limit:.3g}", text)):
                self.table.setItem(row, col, QTableWidgetItem(cell))
            if limit is not None and name in predicted and (value is None or value > limit):
                failing.append(LABELS[name])
        static, dynamic = self.plans()
        parts = [f"{name}: {plan.duration_s:.0f} s" for name, plan in (("static", static), ("dynamic", dynamic))
                 if plan is not None]
        text = "plans within the stand's limits; durations " + ", ".join(parts)
        if failing:
            text += "; predicted above the requirement: " + ", ".join(failing) + " (a longer oscillation helps)"
        self.checked = True
        self.set_check(text, True)

    def is_done(self) -> bool:
        return self.checked

    def validatePage(self) -> bool:
        self.controller.settings.static_plan, self.controller.settings.dynamic_law = self.plans()
        return True
