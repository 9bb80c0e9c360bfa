"""The window walked in the order a person walks it, not the order a test likes: the Estimates tab in
front before there is anything to draw, Back pressed while the stand moves, Save after File > Open."""
import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QWizard

from triadcal.app.cli import main
from triadcal.app.session.report_units import GROUPS
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan

from .conftest import click_and_wait, walk_to_the_extra_step

JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed
STATIC = StaticPlan.standard(6, dwell_s=8.0)
DYNAMIC = HarmonicLaw(still_s=4.0, oscillation_s=30.0)


def run_and_wait(qtbot, controller, methods=("static", "dynamic")):
    controller.settings.static_plan, controller.settings.dynamic_law = STATIC, DYNAMIC
    # The extra step's reading (Table 4's stand: dpsi - dlambda2 = 30'): every parameter separable.
    controller.settings.level_check = LevelCheck(30.0, 0.5)
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert controller.run_procedures(methods)
    assert blocker.args[1], blocker.args[2]


def drawn_points(curve) -> int:
    x, _ = curve.getData()
    return 0 if x is None else len(x)


def test_the_estimates_tab_shown_before_any_data_draws_both_methods_later(qtbot, window, connected):
    """Shown at start-up, with an empty track, it used to lose its plots (pyqtgraph's clear shadowed ours)."""
    plots = window.estimate_plots
    window.tabs.setCurrentWidget(plots)
    window.redraw(force=True)  # the empty track at start-up
    items = len(plots.view.scene().items())
    assert all(plot in plots.view.ci.items for plot in plots.plots.values())
    connected(window.controller)
    run_and_wait(qtbot, window.controller)  # static first, as the engineer's default order
    window.redraw(force=True)
    assert len(plots.view.scene().items()) >= items  # the plots and their items are all still there
    for title, names in GROUPS.items():
        for name in names:
            assert drawn_points(plots.curves[name][0]) > 50, f"{title}: {name} has no dynamic curve"
    static_t = window.controller.static_estimates.arrays()[0]
    for name in ("W0_x", "K_z", "alpha_x"):
        assert drawn_points(plots.static_points[name][0]) >= 1, f"{name} has no static point"

    # Each procedure its own scale: the static run (6 x 8 s dwells) spans the dynamic's 34 s, and the
    # top axis reads the static's own seconds.
    points_x, _ = plots.static_points["W0_x"][0].getData()
    scale = DYNAMIC.duration_s / STATIC.duration_s
    assert points_x[-1] == pytest.approx(static_t[-1] * scale)
    top = plots.plots["bias dW0, mg"].getAxis("top")
    assert top.isVisible() and top.scale == pytest.approx(1 / scale)
    assert plots.plots["bias dW0, mg"].vb.viewRange()[0][1] == pytest.approx(DYNAMIC.duration_s, rel=0.05)
    # One axis of seconds, the engineer's other choice: the static points at their own times.
    plots.time_axes.setCurrentText("one axis of seconds")
    points_x, _ = plots.static_points["W0_x"][0].getData()
    assert points_x[-1] == pytest.approx(static_t[-1]) and not top.isVisible()
    assert plots.plots["bias dW0, mg"].vb.viewRange()[0][1] == pytest.approx(STATIC.duration_s, rel=0.05)


def test_the_sigma_plot_shows_one_named_group_against_its_requirement(qtbot, window, connected):
    plots = window.estimate_plots
    window.tabs.setCurrentWidget(plots)
    connected(window.controller)
    run_and_wait(qtbot, window.controller, ("dynamic",))
    window.redraw(force=True)
    plots.sigma_group.setCurrentText("scale factor dK, %")
    shown = [name for name, curve in plots.sigma_curves.items() if curve.isVisible()]
    assert shown == list(GROUPS["scale factor dK, %"])
    assert all(drawn_points(plots.sigma_curves[name]) > 50 for name in shown)
    assert "dK x" in plots.sigma_plot.titleLabel.text and "dW0" not in plots.sigma_plot.titleLabel.text
    # The line is where U = k u meets the requirement: sigma = required / k (log10 in a log plot).
    settings = window.controller.settings
    required = settings.requirement().required("K_x") / settings.coverage_k
    assert 10 ** plots._sigma_line.value() == pytest.approx(required)
    plots.sigma_group.setCurrentText("stand errors, arcmin")  # the stand's errors are not required of the test
    assert not plots._sigma_line.isVisible()


def test_back_is_off_while_the_stand_moves_and_the_run_step_keeps_its_run(qtbot, window, connected):
    wizard, controller = window.wizard, window.controller
    connected(controller)
    procedures, run = wizard.page_by_name("procedures"), wizard.page_by_name("run")
    while wizard.currentPage() is not procedures:
        wizard.next()
    procedures.static.setChecked(False)
    procedures.dynamic.setChecked(True)
    procedures.oscillation.setValue(30.0)
    wizard.next()
    assert wizard.currentPage() is run
    back = wizard.button(QWizard.BackButton)
    assert back.isEnabled()
    states = []
    # Every change of the page's check line during the run (each re-enabled Back before) is watched.
    run.completeChanged.connect(lambda: states.append((controller.busy, back.isEnabled())))
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS):
        qtbot.mouseClick(run.start_button, Qt.LeftButton)
        assert controller.busy and not back.isEnabled()
        run.set_check("a line while it runs", None)
        assert not back.isEnabled()
    assert (True, False) in states and (True, True) not in states  # off for the whole run
    assert back.isEnabled() and run.isComplete()
    wizard.back()
    wizard.next()  # the same plan: the run that was made, not "press Start"
    assert run.isComplete() and run.check.text().startswith("finished")
    assert all(bar.value() == 1000 for bar in run.bars.values())
    wizard.back()
    procedures.oscillation.setValue(20.0)
    wizard.next()  # another plan: that one has not run
    assert not run.isComplete() and run.check.text() == "press Start"


@pytest.fixture(scope="module")
def session_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("multi") / "session"
    assert main(["simulate", "--modules", "2", "--seed", "4", "--out", str(folder), "--rate-hz", "200",
                 "--still-s", "2", "--oscillation-s", "12"]) == 0
    return folder


def test_file_open_of_a_session_after_a_run_clears_its_estimates_and_saves_at_once(qtbot, window,
                                                                                 session_folder, tmp_path, connected):
    controller = window.controller
    connected(controller)
    run_and_wait(qtbot, controller, ("dynamic",))
    window.tabs.setCurrentWidget(window.estimate_plots)
    window.redraw(force=True)
    assert drawn_points(window.estimate_plots.curves["W0_x"][0]) > 50
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS):
        assert controller.disconnect_devices()
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert window.open_path(session_folder)
    assert blocker.args[1], blocker.args[2]
    window.tabs.setCurrentWidget(window.estimate_plots)
    window.redraw(force=True)
    assert drawn_points(window.estimate_plots.curves["W0_x"][0]) == 0  # the earlier run's curves are gone
    assert np.isnan(controller.static_estimates.arrays()[2]).all() or len(controller.static_estimates.arrays()[0]) == 0

    # Ctrl+S: straight to Save, whatever step the wizard was on; it asks for the operator only.
    window.show_wizard()
    window.wizard.next()  # the engineer had wandered to step 2
    window.show_save_step()
    save = window.wizard.currentPage()
    assert save is window.wizard.page_by_name("save") and window.tabs.currentWidget() is window.results
    save.operator.setText("")
    assert not save.save_button.isEnabled() and "enter the operator" in save.check.text()
    assert not save.serial.isVisible()  # a session's serials are its runs'
    save.operator.setText("A. Tester")
    save.folder.setText(str(tmp_path / "saved"))
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(save.save_button, Qt.LeftButton)
    assert blocker.args[1], blocker.args[2]
    assert (tmp_path / "saved" / "stand.json").exists()


@pytest.fixture
def default_window(qtbot, tmp_path):
    """The window as `triadcal gui` opens it: the built-in plugins and the sim profile (1 kHz), instant."""
    from triadcal.app.gui.app import build_main_window

    win = build_main_window("sim", instant=True, recording_root=tmp_path / "recordings")
    qtbot.addWidget(win)
    win.show()
    yield win
    win.close()


def test_the_default_session_shows_what_the_seed_claims_with_its_reasons(qtbot, default_window):
    """Every default taken: the dynamic run is planned to meet the requirement and does; the static run
    fails only where the simulated stand's 30'/-20' levelling bites, and says so; the corrected static passes."""
    window = default_window
    wizard, controller = window.wizard, window.controller
    window.tabs.setCurrentWidget(window.estimate_plots)  # the Estimates tab in front from the start
    extra = walk_to_the_extra_step(qtbot, window, serial="SN 1")  # step 3 confirms a levelling of 2'
    click_and_wait(qtbot, controller, extra.turn_button)
    click_and_wait(qtbot, controller, extra.read_button)
    assert "off level" in extra.warning.text()  # the 30' the level reads is not the 2' confirmed
    wizard.next()
    procedures = wizard.page_by_name("procedures")
    assert procedures.oscillation.value() == 90.0  # the seed's law, until checked
    click_and_wait(qtbot, controller, procedures.check_button)
    # Proposed: the oscillation the bound needs for dK at k = 2, 15 mg and 1 kHz (about 530 s), +10 %.
    assert 500.0 < procedures.oscillation.value() <= 600.0 and "proposed" in procedures.oscillation_note.text()
    assert controller.settings.dynamic_law.oscillation_s == procedures.oscillation.value()
    assert "predicted above" not in procedures.check.text()
    wizard.next()
    run = wizard.page_by_name("run")
    click_and_wait(qtbot, controller, run.start_button)
    wizard.next()
    results = wizard.page_by_name("results")
    assert results.verdicts == {"static": "fail", "dynamic": "pass", "static corrected": "pass"}
    reasons = window.results.reasons
    assert not reasons["dynamic"] and not reasons["static corrected"]
    assert {"W0_x", "gamma_y"} <= set(reasons["static"])  # where the levelling bites (seed eq. 6)
    assert all("found the stand off level" in r.text and "corrected static" in r.text
               for r in reasons["static"].values())
    assert "step 3 confirmed ±2′" in results.verdict.text()
    for name in ("W0_x", "K_z", "gamma_z"):  # drawn all along: the tab was in front from the start
        assert drawn_points(window.estimate_plots.curves[name][0]) > 50
