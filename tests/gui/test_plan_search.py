"""The procedures step's search for the shortest plan: its progress, its Cancel, the run panel
that forgets the last job, and the requirement in words."""
from PySide6.QtCore import Qt

from triadcal.app.session.planning import readable_requirement

JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed


def test_the_requirement_reads_in_the_tables_names_and_units():
    assert readable_requirement("W0=0.5818mg,angles=4arcmin,dR=1.912mm") == "dW0 0.58 mg, angles 4′, dR 1.9 mm"
    assert readable_requirement("K=120ppm,delta_psi=30arcsec") == "dK 0.012 %, δψ 0.5′"


def test_the_search_shows_its_progress_up_to_the_end(qtbot, window, connected):
    controller, panel = window.controller, window.run_panel
    connected(controller)
    # An earlier job that ended with its progress full: the run panel must not show it during the next one.
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS):
        controller.start_job("stream check", "check_streams", (2.0, controller.settings.K_nominal))
    assert panel.procedure.text() == "stream check: done" and panel.time_left.text() == "" and panel.bar.value() == 0

    procedures = window.wizard.page_by_name("procedures")
    procedures.search_iterations, procedures.search_population = 2, 3
    seen = []

    def look(what, step, steps, unit):  # after the page's own slot: what the page and the run panel show now
        seen.append((procedures.search_progress.value(), procedures.search_progress.maximum(),
                     panel.procedure.text(), panel.time_left.text()))

    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(procedures.search_button, Qt.LeftButton)
        assert not procedures.search_progress.isHidden() and not procedures.cancel_button.isHidden()
        assert not procedures.search_button.isEnabled()
        controller.progress.connect(look)
    assert blocker.args == ["shortest plan", True, "done"]
    values = [value for value, *_ in seen]
    assert values == sorted(values) and values[-1] == seen[-1][1] > 0  # monotone, up to the whole
    assert all(name == "shortest plan" and "of" in left and "2 s" not in left for *_, name, left in seen)
    assert procedures.search_progress.isHidden() and procedures.cancel_button.isHidden()
    assert procedures.search_button.isEnabled() and panel.time_left.text() == ""
    wanted = procedures.comparison.shortest_requirement
    if procedures.comparison.shortest.met:
        assert f"meets {readable_requirement(wanted)} at k" in procedures.shortest_label.text()
    assert wanted not in procedures.shortest_label.text()


def test_cancel_ends_the_search_at_once_and_keeps_the_plans(qtbot, window, connected):
    controller = window.controller
    connected(controller)
    procedures = window.wizard.page_by_name("procedures")  # the full search: about 20 s if it were not cancelled
    steps = []

    def cancel_at_the_first_step(what, step, total, unit):
        steps.append((step, total))
        if len(steps) == 1:
            qtbot.mouseClick(procedures.cancel_button, Qt.LeftButton)

    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(procedures.search_button, Qt.LeftButton)
        controller.progress.connect(cancel_at_the_first_step)
    assert blocker.args == ["shortest plan", False, "aborted"]
    last, total = steps[-1]
    assert last < total / 10  # ended within a few candidates of the click, not at the end
    assert "search cancelled" in procedures.check.text()
    assert procedures.search_progress.isHidden() and procedures.cancel_button.isHidden()
    assert procedures.search_button.isEnabled()
    assert procedures.comparison is None and procedures.plans()[1] == procedures.seed_law()
    assert window.run_panel.time_left.text() == "" and not window.run_panel.abort.isEnabled()
