"""Wizard step 4, the extra step (METHOD.md section 5 item 2): nothing passes for a reading nobody
took, skipping is explicit, and a reading beyond the levelling step 3 confirmed is flagged."""

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QWizard

from triadcal.app.gui.wizard.level_pages import off_level_warning
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.simulate import preset

from .conftest import click_and_wait, walk_to_the_extra_step

JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed
TABLE2_LEVELLING_ARCMIN = 2.0  # METHOD.md Table 2: the 10 mg class at +-2 g (the test profile's)


def next_enabled(wizard) -> bool:
    return wizard.button(QWizard.NextButton).isEnabled()


@pytest.fixture
def extra(qtbot, window):
    """The extra step, reached with step 3's box ticked and the stand homed."""
    page = walk_to_the_extra_step(qtbot, window)
    wizard = window.wizard
    assert wizard.currentPage() is page
    return page


def test_step_3_stores_the_levelling_it_confirmed(window, extra):
    settings = window.controller.settings
    assert settings.levelled_within_arcmin == pytest.approx(TABLE2_LEVELLING_ARCMIN, rel=0.05)
    window.wizard.back()
    window.wizard.page_by_name("level").levelled.setChecked(False)
    assert settings.levelled_within_arcmin is None


def test_the_reading_field_is_empty_until_read(qtbot, window, extra):
    wizard, settings = window.wizard, window.controller.settings
    assert extra.value.text() == "" and extra.value.placeholderText() == "read the level"
    assert settings.level_check is None
    assert not extra.accept_button.isEnabled()
    assert not extra.isComplete() and not next_enabled(wizard)
    click_and_wait(qtbot, window.controller, extra.turn_button)
    assert not extra.isComplete() and not next_enabled(wizard)  # at position, still unmeasured

    qtbot.keyClicks(extra.value, "abc")
    qtbot.mouseClick(extra.accept_button, Qt.LeftButton)
    assert "reading δψ − δλ₂ (arcmin): not a number: 'abc'" in extra.check.text() and settings.level_check is None
    extra.value.clear()
    qtbot.keyClicks(extra.value, "0.4")
    assert extra.accept_button.isEnabled()
    assert not extra.isComplete()  # typed, not yet used
    qtbot.mouseClick(extra.accept_button, Qt.LeftButton)
    assert settings.level_check == LevelCheck(0.4, 0.5)
    assert extra.isComplete() and next_enabled(wizard)

    qtbot.keyClicks(extra.value, "5")  # 0.45: no longer the reading that was used
    assert settings.level_check is None and not next_enabled(wizard)
    extra.value.clear()
    assert not extra.accept_button.isEnabled()


def test_the_sigma_default_says_where_it_comes_from(extra):
    assert extra.sigma.text() == "0.5"
    note = extra.sigma_source.text()
    assert "0.5′" in note and "±30″" in note and "METHOD.md section 5" in note


def test_skipping_is_explicit_and_says_what_is_lost(qtbot, window, extra):
    wizard, settings = window.wizard, window.controller.settings
    assert not next_enabled(wizard)
    extra.skip.setChecked(True)
    assert next_enabled(wizard)
    assert extra.skip_note.isVisible() and "not separable" in extra.skip_note.text()
    assert not extra.accept_button.isEnabled() and not extra.read_button.isEnabled()
    assert settings.level_check is None and settings.meta().level_check is None
    extra.skip.setChecked(False)
    assert not next_enabled(wizard) and not extra.skip_note.isVisible()


def test_a_reading_beyond_the_confirmed_levelling_is_flagged(qtbot, window, extra):
    controller = window.controller
    click_and_wait(qtbot, controller, extra.turn_button)
    click_and_wait(qtbot, controller, extra.read_button)  # the simulated stand is 30' off level (Table 4)
    truth_arcmin = np.degrees(preset("table4-exp1", np.random.default_rng(0)).truth.stand.level_check) * 60
    read = controller.settings.level_check.delta_psi_minus_delta_lambda2_arcmin
    assert read == pytest.approx(truth_arcmin, abs=2.0)
    warning = extra.warning.text()
    assert extra.warning.isVisible()
    assert f"about {abs(read):.0f}′ off level" in warning and "step 3 confirmed ±2′" in warning
    assert "Re-level" in warning and "static method" in warning
    assert extra.isComplete()  # going on is the engineer's choice

    for typed, warned in (("29.6", True), ("0.4", False)):
        extra.value.clear()
        qtbot.keyClicks(extra.value, typed)
        qtbot.mouseClick(extra.accept_button, Qt.LeftButton)
        assert extra.warning.isVisible() is warned, typed


def test_the_warning_threshold_is_the_confirmed_levelling_plus_three_sigma():
    # 2' confirmed, the reading +-0.5': up to 2 + 3 * 0.5 = 3.5' is within what the level can show.
    assert off_level_warning(LevelCheck(3.4, 0.5), 2.0) is None
    assert off_level_warning(LevelCheck(-3.6, 0.5), 2.0) is not None
    assert off_level_warning(LevelCheck(29.6, 10.0), 2.0) is None  # a reading this poor proves nothing
    assert off_level_warning(LevelCheck(29.6, 0.5), None) is None  # nothing confirmed, nothing contradicted


def test_the_page_speaks_greek_and_shows_the_level(extra):
    assert extra.picture.renderer().isValid()
    text = extra.instruction.text()
    assert "δψ − δλ₂" in text and "λ₁ = 90°" in text and "λ₂ = 0" in text
    assert "dpsi" not in text and "lambda" not in text
    assert "λ₁ = 90°" in extra.turn_button.text()


def test_coming_back_from_step_3_asks_for_a_new_reading(qtbot, window, extra):
    """Step 3 may have re-levelled and re-homed the stand: the old reading and position no longer hold."""
    wizard, settings = window.wizard, window.controller.settings
    click_and_wait(qtbot, window.controller, extra.turn_button)
    click_and_wait(qtbot, window.controller, extra.read_button)
    assert settings.level_check is not None and extra.warning.isVisible()
    wizard.back()
    wizard.next()
    assert settings.level_check is None and extra.value.text() == "" and not extra.warning.isVisible()
    assert not next_enabled(wizard) and "turn the stand" in extra.check.text()
