"""Steps 3 and 4: level and home the stand; the extra step's level reading at λ₁ = 90°
(METHOD.md section 5 item 2), checked against the levelling step 3 confirmed."""
from __future__ import annotations

import math

from PySide6.QtCore import Qt
from PySide6.QtSvgWidgets import QSvgWidget
from PySide6.QtWidgets import QCheckBox, QFormLayout, QHBoxLayout, QLabel, QLineEdit, QPushButton

from triadcal.estimator.model import LevelCheck
from triadcal.plugins.level_manual.form import SIGMA_LABEL, VALUE_LABEL, parse_level_entry
from triadcal.resources import resource_dir

from .common import WARNING_STYLE, StepPage

PICTURE = resource_dir("icons") / "extra-step-level.svg"
READING_LABEL, READING_SIGMA_LABEL = "reading δψ − δλ₂ (arcmin)", "its 1σ (arcmin)"
# METHOD.md section 5: a quadrant or spirit level reads to ±30″; the engineer's own level may differ.
DEFAULT_SIGMA_ARCMIN = 0.5
BEYOND_SIGMAS = 3.0  # readings more sigmas than this past the confirmed levelling are not the level's scatter
NOTE_STYLE = "color: #444; padding-left: 22px"


def off_level_warning(reading: LevelCheck, confirmed_arcmin: float | None) -> str | None:
    """The warning when the level reads the stand off by more than step 3 confirmed, beyond
    what the reading's own uncertainty explains; None when it agrees (or nothing was confirmed)."""
    z = abs(reading.delta_psi_minus_delta_lambda2_arcmin)
    if confirmed_arcmin is None or z - confirmed_arcmin <= BEYOND_SIGMAS * reading.sigma_arcmin:
        return None
    return (f"The level reads {z:.1f}′: the stand seems about {z:.0f}′ off level (or the platter's zero δλ₂ is "
            f"off by that much), though step 3 confirmed ±{confirmed_arcmin:.2g}′. Re-level the stand (Back to "
            "step 3), home it and read again; or go on: the dynamic method estimates the levelling anyway, but "
            "the static method's results will be biased by it.")


class LevelHomePage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "3. Level and home the stand", "")
        self.levelled = QCheckBox("")
        self.levelled.toggled.connect(self._confirm)
        self.home_button = QPushButton("Home the stand (λ₁ = 0, λ₂ = 0)")
        self.home_button.clicked.connect(self._home)
        self.homed_at = None
        self.tolerance_arcmin = 0.0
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
        self.tolerance_arcmin = r.levelling_arcmin
        self.set_instruction(
            f"Level the stand's base with a quadrant or spirit level to within {r.levelling_arcmin:.2g}′ "
            f"(the requirement for a {r.accuracy_class_mg:g} mg class, see Tools > Requirements calculator), "
            "tick the box, then home both axes. The dynamic method estimates the residual levelling errors; "
            "the static method relies on this levelling.")
        self.levelled.setText(f"the base is level within {r.levelling_arcmin:.2g}′")
        # A box ticked for another class's tolerance confirmed something else.
        if self.controller.settings.levelled_within_arcmin not in (None, self.tolerance_arcmin):
            self.levelled.setChecked(False)
        self.set_check("tick the box and home the stand", None)

    def _confirm(self, on: bool) -> None:
        self.controller.settings.levelled_within_arcmin = self.tolerance_arcmin if on else None
        self.completeChanged.emit()

    def _home(self) -> None:
        if self.devices() is None:
            return
        self.run_job("homing", "move", (0.0, 0.0), self._homed, streams=True)

    def _homed(self, angles) -> None:
        self.homed_at = angles
        self.set_check(f"homed: λ₁ = {math.degrees(angles[0]):.3f}°, λ₂ = {math.degrees(angles[1]):.3f}°", True)

    def is_done(self) -> bool:
        return self.homed_at is not None and self.levelled.isChecked()


class ExtraStepPage(StepPage):
    def __init__(self, controller):
        super().__init__(controller, "4. The extra step: level the platter's y₂ axis", (
            "Turn the stand to λ₁ = 90°, λ₂ = 0. Put the quadrant level on the platter's top edge along its y₂ "
            "axis and read it: the reading is z = δψ − δλ₂, the base's tilt less the platter sensor's zero (0 "
            "when you zeroed the platter on the level). Enter it, or read it from a level device. Without it δλ₂, "
            "γ<sub>y</sub> and γ<sub>z</sub> cannot be told apart."))
        self.instruction.setTextFormat(Qt.RichText)
        self.picture = QSvgWidget(str(PICTURE))
        self.picture.renderer().setAspectRatioMode(Qt.KeepAspectRatio)
        size = self.picture.renderer().defaultSize()
        self.picture.setFixedHeight(size.height())
        self.picture.setMaximumWidth(size.width())
        self.turn_button = QPushButton("Turn to λ₁ = 90°, λ₂ = 0")
        self.turn_button.clicked.connect(self._turn)
        self.value = QLineEdit()
        self.value.setPlaceholderText("read the level")
        self.sigma = QLineEdit(f"{DEFAULT_SIGMA_ARCMIN:g}")
        self.sigma_source = QLabel(f"default {DEFAULT_SIGMA_ARCMIN:g}′: the ±30″ of the quadrant level METHOD.md "
                              "section 5 assumes; enter your level's stated accuracy if it differs")
        self.sigma_source.setWordWrap(True)
        self.sigma_source.setStyleSheet("color: #555")
        for field in (self.value, self.sigma):
            field.textChanged.connect(lambda _text: self._entry_changed())
            field.textEdited.connect(lambda _text: self._entry_edited())
        self.accept_button = QPushButton("Use this reading")
        self.accept_button.setEnabled(False)
        self.accept_button.clicked.connect(self._accept_entry)
        self.read_button = QPushButton("Read from the level device")
        self.read_button.clicked.connect(self._read_device)
        self.reading_label = QLabel("no reading yet")
        self.warning = QLabel("")
        self.warning.setWordWrap(True)
        self.warning.setStyleSheet(WARNING_STYLE)
        self.warning.hide()
        self.skip = QCheckBox("Skip this step (no level at hand)")
        self.skip.toggled.connect(self._skip_toggled)
        self.skip_note = QLabel("Skipped: without the level reading δλ₂, γ<sub>y</sub> and γ<sub>z</sub> cannot be "
                                "told apart; the results report them as not separable.")
        self.skip_note.setTextFormat(Qt.RichText)
        self.skip_note.setWordWrap(True)
        self.skip_note.setStyleSheet(NOTE_STYLE)
        self.skip_note.hide()
        self.at_position = False
        row = QHBoxLayout()
        row.addWidget(self.turn_button)
        row.addStretch(1)
        form = QFormLayout()
        form.addRow(READING_LABEL, self.value)
        form.addRow(READING_SIGMA_LABEL, self.sigma)
        form.addRow("", self.sigma_source)
        buttons = QHBoxLayout()
        buttons.addWidget(self.accept_button)
        buttons.addWidget(self.read_button)
        buttons.addStretch(1)
        layout = self.body()
        layout.addWidget(self.picture, 0, Qt.AlignHCenter)
        layout.addLayout(row)
        layout.addLayout(form)
        layout.addLayout(buttons)
        layout.addWidget(self.reading_label)
        layout.addWidget(self.warning)
        layout.addWidget(self.skip)
        layout.addWidget(self.skip_note)
        layout.addStretch(1)
        layout.addWidget(self.check)
        self._measuring = (self.turn_button, self.value, self.sigma, self.read_button)

    def initializePage(self) -> None:
        # Entered from step 3: the stand was re-homed (or re-levelled), so an earlier reading no longer holds.
        self.at_position = False
        self.value.clear()
        self._forget("no reading yet")
        self.set_check("skipped: no level reading in this session" if self.skip.isChecked()
                       else "turn the stand first", None)

    def _entry_changed(self) -> None:
        self.accept_button.setEnabled(not self.skip.isChecked() and bool(self.value.text().strip())
                                      and bool(self.sigma.text().strip()))

    def _entry_edited(self) -> None:
        # A typed change is not the reading taken: it must be used (or read) again.
        if self.controller.settings.level_check is not None:
            self._forget("changed: press Use this reading")
            self.set_check("the fields changed: press Use this reading", None)

    def _forget(self, why: str) -> None:
        self.controller.settings.level_check = None
        self.reading_label.setText(why)
        self.warning.hide()

    def _skip_toggled(self, skipped: bool) -> None:
        for widget in self._measuring:
            widget.setEnabled(not skipped)
        self._entry_changed()
        self.skip_note.setVisible(skipped)
        if skipped:
            self.value.clear()
            self._forget("no reading: step skipped")
            self.set_check("skipped: no level reading in this session", None)
        else:
            self.set_check("turn the stand first" if not self.at_position else
                           "now level y₂ and enter the reading, or skip the step", None)

    def _turn(self) -> None:
        if self.devices() is None:
            return
        self.run_job("turn to λ₁ = 90°", "move", (math.pi / 2, 0.0), self._turned, streams=True)

    def _turned(self, angles) -> None:
        self.at_position = True
        self.set_check(f"at λ₁ = {math.degrees(angles[0]):.3f}°, λ₂ = {math.degrees(angles[1]):.3f}°: now level y₂ "
                       "and enter the reading, or skip the step", None)

    def _accept_entry(self) -> None:
        try:
            self._take(parse_level_entry(self.value.text(), self.sigma.text()), "entered")
        except ValueError as exc:
            self.set_check(str(exc).replace(VALUE_LABEL, READING_LABEL).replace(SIGMA_LABEL, READING_SIGMA_LABEL),
                           False)

    def _read_device(self) -> None:
        if self.devices() is None:
            return
        self.run_job("level reading", "read_level", (), lambda reading: self._take(reading, "from the level device"))

    def _take(self, reading: LevelCheck, how: str) -> None:
        if not self.at_position:
            self.set_check("turn the stand to λ₁ = 90° first: the reading is only valid there", False)
            return
        self.controller.settings.level_check = reading
        self.value.setText(f"{reading.delta_psi_minus_delta_lambda2_arcmin:.2f}")
        self.sigma.setText(f"{reading.sigma_arcmin:.2f}")
        self.reading_label.setText(f"reading {how}: δψ − δλ₂ = {reading.delta_psi_minus_delta_lambda2_arcmin:.2f}"
                                   f" ± {reading.sigma_arcmin:.2f}′")
        self.controller.log.emit(self.reading_label.text())
        warning = off_level_warning(reading, self.controller.settings.levelled_within_arcmin)
        self.warning.setText(warning or "")
        self.warning.setVisible(warning is not None)
        if warning is not None:
            self.controller.log.emit(warning)
        self.set_check("reading taken" if warning is None else "reading taken: see the warning above",
                       True if warning is None else None)

    def is_done(self) -> bool:
        return self.skip.isChecked() or (self.at_position and self.controller.settings.level_check is not None)
