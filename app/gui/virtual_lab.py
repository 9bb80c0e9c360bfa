"""The virtual lab: set the truth of a virtual module and stand (or draw it at random), run
the static and the dynamic method back to back on it, and see both against the truth.
The seed's teaching use; it runs on the simulated devices only.

A scenario (a simulator preset, a random seed) fills the truth table; every value in it
can then be edited, and the run uses the table as it stands."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QFormLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QSpinBox,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
)

from triadcal.app.session.profile import DeviceChoice
from triadcal.app.session.report_units import DISPLAYED, LABELS, UNITS
from triadcal.estimator.deviation import deviation
from triadcal.estimator.model import ARCMIN, AXES, MISALIGNMENT_NAMES, StandErrors
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.simulate import Truth, preset, triad_from_deviations, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.registry import DEVICE_KINDS

from .wizard.common import spin

LAB_PRESETS = ("table4-exp1", "table4-exp2", "table5-like", "random-dynamic")


class VirtualLabDialog(QDialog):
    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.controller = controller
        self.setWindowTitle("Virtual lab: both methods on one virtual module, against the truth")
        self.preset = QComboBox()
        self.preset.addItems(LAB_PRESETS)
        self.seed = QSpinBox()
        self.seed.setRange(0, 1_000_000)
        self.draw = QPushButton("Draw a module at random (Table 3 sigmas)")
        self.draw.clicked.connect(self._draw_random)
        self.rate = spin(1000.0, 50.0, 5000.0, 0, "Hz", step=100.0)
        self.dwell = spin(20.0, 8.0, 600.0, 1, "s")
        self.instant = QCheckBox("instant: no waiting for the virtual stand")
        self.instant.setChecked(True)
        self.truth_table = QTableWidget(0, 3)
        self.truth_table.setHorizontalHeaderLabels(("parameter", "truth (editable)", "unit"))
        self.truth_table.verticalHeader().setVisible(False)
        self.truth_table.horizontalHeader().setSectionResizeMode(QHeaderView.Stretch)
        self.run_button = QPushButton("Run static, then dynamic")
        self.run_button.clicked.connect(self.run)
        self.status = QLabel("Choose a scenario or draw a module, edit any true value in the table (dtheta_c is "
                             "the base's tilt about the outer axis), then run. The results appear in the main "
                             "window's Results tab with the truth beside them and each method's error; the "
                             "Estimates tab shows the true values as dashed lines.")
        self.status.setWordWrap(True)
        form = QFormLayout()
        form.addRow("scenario", self.preset)
        form.addRow("random seed", self.seed)
        form.addRow(self.draw)
        form.addRow("sample rate", self.rate)
        form.addRow("static dwell per position (12 positions)", self.dwell)
        form.addRow(self.instant)
        left = QVBoxLayout()
        left.addLayout(form)
        left.addWidget(self.run_button)
        left.addWidget(self.status)
        left.addStretch(1)
        layout = QHBoxLayout(self)
        layout.addLayout(left, 1)
        layout.addWidget(self.truth_table, 1)
        self.preset.currentTextChanged.connect(self.show_truth)
        self.seed.valueChanged.connect(self.show_truth)
        controller.job_finished.connect(self._on_finished)
        self.show_truth()
        self.resize(900, 560)

    def _draw_random(self) -> None:
        self.preset.setCurrentText("random-dynamic")
        self.seed.setValue(int(np.random.default_rng().integers(0, 1_000_000)))

    def scenario(self):
        return preset(self.preset.currentText(), np.random.default_rng(self.seed.value()))

    def show_truth(self) -> None:
        """Fill the table from the scenario, in report units (dK %, dW0 mg, arcmin, mm)."""
        config = self.scenario()
        truth = config.truth.as_result().flat()
        nominal = Nominal(tuple(config.K_nominal), tuple(config.W0_nominal))
        self.truth_table.setRowCount(0)
        for name in DISPLAYED:
            row = self.truth_table.rowCount()
            self.truth_table.insertRow(row)
            label, unit = QTableWidgetItem(LABELS[name]), QTableWidgetItem(UNITS[name])
            for item in (label, unit):
                item.setFlags(item.flags() & ~Qt.ItemIsEditable)
            label.setData(Qt.UserRole, name)
            self.truth_table.setItem(row, 0, label)
            self.truth_table.setItem(row, 1, QTableWidgetItem(f"{deviation(name, truth[name], nominal):.3f}"))
            self.truth_table.setItem(row, 2, unit)

    def table_values(self) -> dict[str, float]:
        """The table's values by flat name; ValueError names a cell that is not a number."""
        out = {}
        for row in range(self.truth_table.rowCount()):
            name = self.truth_table.item(row, 0).data(Qt.UserRole)
            text = self.truth_table.item(row, 1).text()
            try:
                out[name] = float(text)
            except ValueError:
                raise ValueError(f"truth of {LABELS[name]}: not a number: {text!r}") from None
        return out

    def config(self):
        """The scenario with the table's truth and the chosen sample rate."""
        base = self.scenario()
        v = self.table_values()
        triad = triad_from_deviations([v[f"W0_{a}"] for a in AXES], [v[f"K_{a}"] for a in AXES],
                                      {n: v[n] for n in MISALIGNMENT_NAMES}, base.K_nominal, base.W0_nominal)
        triad = replace(triad, nonlinearity=base.truth.triad.nonlinearity)
        stand = StandErrors(dpsi=v["delta_psi"] * ARCMIN, dtheta=v["delta_theta_c"] * ARCMIN,
                            dlambda2=v["delta_lambda2"] * ARCMIN)  # dtheta_c as the base's tilt, dlambda1 = 0
        truth = Truth(triad, stand, np.array([v[f"dR_{a}"] for a in AXES]) / 1e3)
        return with_overrides(base, truth=truth, sample_rate_hz=self.rate.value())

    def run(self) -> bool:
        c = self.controller
        if c.busy:
            self.status.setText("a job is running; wait for it or abort it first")
            return False
        try:
            config = self.config()
        except ValueError as exc:
            self.status.setText(str(exc))
            return False
        settings = {"preset": self.preset.currentText(), "seed": self.seed.value(), "config": config}
        c.instant = self.instant.isChecked()
        # Three jobs in a chain, each in the engine: connect the virtual rig, read its level, run both methods.
        started = c.connect_devices({kind: DeviceChoice("sim", dict(settings)) for kind in DEVICE_KINDS},
                                    then=lambda summary: self._read_level(config))
        self.status.setText("connecting the virtual rig..." if started else "could not start: see the log")
        self.run_button.setEnabled(not started)
        return started

    def _read_level(self, config) -> None:
        c = self.controller
        s = c.settings
        s.K_nominal, s.W0_nominal = tuple(config.K_nominal), tuple(config.W0_nominal)
        s.R_nominal_mm = tuple(1e3 * r for r in config.R_nominal_m)
        s.known_dR_mm = tuple(float(x) * 1e3 for x in config.truth.delta_R_m)
        s.static_plan = StaticPlan.standard(12, dwell_s=self.dwell.value())
        s.dynamic_law = HarmonicLaw()
        c.truth = config.truth.as_result()
        c.start_job("level reading", "read_level", (), self._run_both)

    def _run_both(self, reading) -> None:
        c = self.controller
        c.settings.level_check = reading
        methods = c.settings.methods()  # both, in the session's order
        started = c.run_procedures(methods)
        self.status.setText(f"running {', then '.join(methods)}..." if started else "could not start: see the log")

    def _on_finished(self, name: str, ok: bool, message: str) -> None:
        if name in ("connect", "level reading") and not ok:
            self.run_button.setEnabled(True)
            self.status.setText(f"the virtual rig could not be {'opened' if name == 'connect' else 'read'}: {message}")
            return
        if name != "calibration":
            return
        self.run_button.setEnabled(True)
        self.status.setText("done: see the Results and Estimates tabs" if ok else f"stopped: {message}")
