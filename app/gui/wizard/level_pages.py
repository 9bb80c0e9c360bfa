"""Steps 3 and 4: level and home the stand; the extra step's level reading at lambda1 = 90 deg."""
from __future__ import annotations

import math

from PySide6.QtWidgets import QCheckBox, QFormLayout, QHBoxLayout, QLabel, QLineEdit, QPushButton

from triadcal.app.session.jobs import move_and_settle
from triadcal.plugins.level_manual.form import SIGMA_LABEL, VALUE_LABEL, parse_level_entry

from .common import StepPage


class LevelHomePage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "3. Level and home the stand", "")
        self.levelled = QCheckBox("")
        self.levelled.toggled.connect(lambda _on: self.completeChanged.emit())
        self.home_button = QPushButton("Home the stand (lambda1 = 0, lambda2 = 0)")
        self.home_button.clicked.connect(self._home)
        self.homed_at = None
        layout = self.body()
        layout.addWidget(self.levelled)
        row = QHBoxLayout()
        row.addWidget(self.home_button)
        row.addStretch(1)
        layout.addLayout(row)
        layout.addStretch(1)
        layout.addWidget(self.check)

    def initializePage(self) -> None:
        r = self.controller.settings.requirement()
        self.set_instruction(
            f"Level the stand's base with a quadrant or spirit level to within {r.levelling_arcmin:.2g} arcmin "
            f"(the requirement for a {r.accuracy_class_mg:g} mg class, see Tools > Requirements calculator), "
            "tick the box, then home both axes. The dynamic method estimates the residual levelling errors; "
            "the static method relies on this levelling.")
        self.levelled.setText(f"the base is level within {r.levelling_arcmin:.2g} arcmin")
        self.set_check("tick the box and home the stand", None)

    def _home(self) -> None:
        devices = self.devices()
        if devices is None:
            return
        self.run_job("homing", lambda listener: move_and_settle(devices, 0.0, 0.0, listener), self._homed,
                     streams=True)

    def _homed(self, angles) -> None:
        self.homed_at = angles
        self.set_check(f"homed: lambda1 = {math.degrees(angles[0]):.3f} deg, "
                       f"lambda2 = {math.degrees(angles[1]):.3f} deg", True)

    def is_done(self) -> bool:
        return self.homed_at is not None and self.levelled.isChecked()


class ExtraStepPage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "4. The extra step: level the platter's y2 axis", (
            "Turn the stand to lambda1 = 90 deg, lambda2 = 0. Put the level on the platter along its y2 axis and "
            "read it (±30 arcsec): the reading is dpsi - dlambda2 (0 when you zeroed the platter on the level). "
            "Enter it and its 1-sigma, or read it from a level device. Without it dlambda2, gamma_y and gamma_z "
            "cannot be told apart."))
        self.turn_button = QPushButton("Turn to lambda1 = 90 deg, lambda2 = 0")
        self.turn_button.clicked.connect(self._turn)
        self.value = QLineEdit("0.0")
        self.sigma = QLineEdit("0.5")
        self.accept_button = QPushButton("Use this reading")
        self.accept_button.clicked.connect(self._accept_entry)
        self.read_button = QPushButton("Read from the level device")
        self.read_button.clicked.connect(self._read_device)
        self.reading_label = QLabel("no reading yet")
        self.at_position = False
        row = QHBoxLayout()
        row.addWidget(self.turn_button)
        row.addStretch(1)
        form = QFormLayout()
        form.addRow(VALUE_LABEL, self.value)
        form.addRow(SIGMA_LABEL, self.sigma)
        buttons = QHBoxLayout()
        buttons.addWidget(self.accept_button)
        buttons.addWidget(self.read_button)
        buttons.addStretch(1)
        layout = self.body()
        layout.addLayout(row)
        layout.addLayout(form)
        layout.addLayout(buttons)
        layout.addWidget(self.reading_label)
        layout.addStretch(1)
        layout.addWidget(self.check)

    def initializePage(self) -> None:
        self.set_check("turn the stand first", None)

    def _turn(self) -> None:
        devices = self.devices()
        if devices is None:
            return
        self.run_job("turn to 90 deg", lambda listener: move_and_settle(devices, math.pi / 2, 0.0, listener),
                     self._turned, streams=True)

    def _turned(self, angles) -> None:
        self.at_position = True
        self.set_check(f"at lambda1 = {math.degrees(angles[0]):.3f} deg, lambda2 = {math.degrees(angles[1]):.3f} "
                       "deg: now level y2 and enter the reading", None)

    def _accept_entry(self) -> None:
        try:
            self._take(parse_level_entry(self.value.text(), self.sigma.text()), "entered")
        except ValueError as exc:
            self.set_check(str(exc), False)

    def _read_device(self) -> None:
        if self.devices() is None:
            return
        level = self.controller.devices.level
        self.run_job("level reading", lambda listener: level.read_level(), lambda r: self._take(r, "read"))

    def _take(self, reading, how: str) -> None:
        if not self.at_position:
            self.set_check("turn the stand to lambda1 = 90 deg first: the reading is only valid there", False)
            return
        self.controller.settings.level_check = reading
        self.value.setText(f"{reading.delta_psi_minus_delta_lambda2_arcmin:.2f}")
        self.sigma.setText(f"{reading.sigma_arcmin:.2f}")
        self.reading_label.setText(f"level reading {how}: dpsi - dlambda2 = "
                                   f"{reading.delta_psi_minus_delta_lambda2_arcmin:.2f} "
                                   f"± {reading.sigma_arcmin:.2f} arcmin")
        self.controller.log.emit(self.reading_label.text())
        self.set_check("reading taken", True)

    def is_done(self) -> bool:
        return self.at_position and self.controller.settings.level_check is not None
