"""The wizard end to end on the simulated devices in instant mode: static, dynamic, both."""

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QTableWidget

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import read_run
from triadcal.estimator.simulate import preset

JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed


def click_and_wait(qtbot, controller, button):
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(button, Qt.LeftButton)
    name, ok, message = blocker.args
    assert ok, f"{name}: {message}"


def go_next(wizard):
    page = wizard.currentPage()
    assert page.isComplete(), f"{page.title()}: {page.check.text()}"
    wizard.next()
    assert wizard.currentPage() is not page


def drive_to_results(qtbot, window, methods, known_dR=None, accuracy="10 mg", shortest=False, plan="seed"):
    wizard, controller = window.wizard, window.controller
    session = wizard.page_by_name("session")
    assert not session.isComplete()  # operator and serial are required
    session.operator.setText("A. Tester")
    session.serial.setText("SN 0042")
    session.accuracy.setCurrentText(accuracy)
    if known_dR is not None:
        session.known_offset.setChecked(True)
        for box, value in zip(session.dR_row.findChildren(type(session.range_g)), known_dR):
            box.setValue(value)
    go_next(wizard)

    connect = wizard.page_by_name("connect")
    assert not connect.isComplete()
    click_and_wait(qtbot, controller, connect.connect_button)  # in the engine's process: a job too
    click_and_wait(qtbot, controller, connect.check_button)
    assert controller.stream_check.output_rate_hz == pytest.approx(200.0, rel=1e-3)
    assert np.allclose(controller.stream_check.noise_mg, 15.0, rtol=0.15)  # the preset's white noise
    assert abs(controller.stream_check.output_timing.rate_error_ppm) < 500  # the simulated module keeps time
    assert "against the host's clock: accelerometer" in connect.report.text()
    go_next(wizard)

    level = wizard.page_by_name("level")
    click_and_wait(qtbot, controller, level.home_button)
    assert not level.isComplete()  # the levelling box is not ticked yet
    level.levelled.setChecked(True)
    go_next(wizard)

    extra = wizard.page_by_name("extra")
    extra.accept_button.click()
    assert not extra.isComplete() and "turn the stand" in extra.check.text()
    click_and_wait(qtbot, controller, extra.turn_button)
    click_and_wait(qtbot, controller, extra.read_button)
    truth = preset("table4-exp1", np.random.default_rng(0)).truth.stand
    reading = controller.settings.level_check
    assert reading.delta_psi_minus_delta_lambda2_arcmin == pytest.approx(np.degrees(truth.level_check) * 60, abs=2.0)
    go_next(wizard)

    procedures = wizard.page_by_name("procedures")
    procedures.static.setChecked("static" in methods)
    procedures.dynamic.setChecked("dynamic" in methods)
    procedures.positions.setCurrentText("6")
    procedures.dwell.setValue(8.0)
    procedures.oscillation.setValue(60.0)
    if shortest:  # the planner's shortest oscillation for the requirement, then the check agrees with it
        click_and_wait(qtbot, controller, procedures.cut_button)
        assert procedures.oscillation.value() != 60.0 and "is met after" in procedures.check.text()
    if plan == "shortest":  # the planner's search, kept small: a handful of generations
        procedures.search_iterations, procedures.search_population = 3, 5
        click_and_wait(qtbot, controller, procedures.search_button)
        assert procedures.use_shortest.isChecked() and "shortest plan found" in procedures.check.text()
    click_and_wait(qtbot, controller, procedures.check_button)
    if shortest:
        assert "predicted above the requirement" not in procedures.check.text()
    if "dynamic" in methods:
        cells = {procedures.table.item(r, 0).text(): procedures.table.item(r, 3).text()
                 for r in range(procedures.table.rowCount())}
        assert float(cells["dW0 x"]) < 0.6  # the CRLB of 60 s at 200 Hz is well within Table 2's 0.6 mg
    go_next(wizard)

    run = wizard.page_by_name("run")
    click_and_wait(qtbot, controller, run.start_button)
    # with both, the static run corrected by the dynamic run's levelling too
    corrected = {"static corrected"} if {"static", "dynamic"} <= set(methods) else set()
    assert set(controller.session.results) == set(methods) | corrected
    go_next(wizard)
    return wizard.page_by_name("results")


def table_cells(table):
    return [[table.item(r, c).text() for c in range(table.columnCount())] for r in range(table.rowCount())]


def test_static_and_dynamic_side_by_side_then_saved(qtbot, window, tmp_path):
    results = drive_to_results(qtbot, window, ("static", "dynamic"), known_dR=(15.0, 9.0, 5.0))
    controller = window.controller
    truth = preset("table4-exp1", np.random.default_rng(0)).truth.as_result().flat()
    dynamic = controller.session.results["dynamic"].flat()
    sigma = controller.session.results["dynamic"].flat_sigma()
    for name in ("W0_x", "K_z", "alpha_y", "delta_psi", "dR_x"):
        assert abs(dynamic[name] - truth[name]) < 5 * sigma[name], name
    static = controller.session.results["static"].flat()
    assert static["K_x"] == pytest.approx(truth["K_x"], rel=2e-3)

    # Shown once, in the Results tab; the wizard's step says the verdicts and points there.
    panel = window.results
    assert window.tabs.currentWidget() is panel and not results.findChildren(QTableWidget)
    assert results.verdicts.keys() == {"static", "static corrected", "dynamic"} and "static: " in results.verdict.text()
    rows = table_cells(panel.estimates)
    shown = {(r[0], r[1]): r for r in rows}
    assert ("static", "dK x") in shown and ("dynamic", "dR x") in shown
    assert shown[("dynamic", "dW0 x")][6] in ("pass", "fail")
    # U = k u with the session's k (2 by default) beside the requirement
    u = controller.session.results["dynamic"].flat_sigma()["W0_x"] / controller.settings.K_nominal[0] * 1e3
    assert float(shown[("dynamic", "dW0 x")][4]) == pytest.approx(2 * u, rel=5e-3)
    # The static run corrected by the dynamic run's levelling is in the session, closer to the truth.
    corrected = controller.session.results["static corrected"].flat()
    assert abs(corrected["gamma_y"] - truth["gamma_y"]) < abs(static["gamma_y"] - truth["gamma_y"]) / 5
    # Table 5 form: static, static corrected, dynamic and the differences from the dynamic.
    comparison = table_cells(panel.comparison)
    header = [panel.comparison.horizontalHeaderItem(c).text() for c in range(panel.comparison.columnCount())]
    assert header[2:] == ["static", "static corrected", "dynamic", "dynamic - static", "dynamic - static corrected"]
    k_x = next(r for r in comparison if r[0] == "K x")
    assert float(k_x[5]) == pytest.approx(dynamic["K_x"] - static["K_x"], abs=0.01)
    # The dR check against the fixture offset given on page 1 (the true dR): it shows estimate - known.
    dR_est = controller.session.results["dynamic"].values.delta_R_mm
    expected = ", ".join(f"{e - k:+.1f}" for e, k in zip(dR_est, (15.0, 9.0, 5.0)))
    assert f"differences ({expected}) mm" in panel.lever_arm.text()
    window.wizard.next()

    save = window.wizard.page_by_name("save")
    save.folder.setText(str(tmp_path / "out"))
    click_and_wait(qtbot, controller, save.save_button)
    out = tmp_path / "out"
    assert (out / "SN_0042-report.pdf").read_bytes().startswith(b"%PDF")  # app.report's content has its own tests
    cal = CalibrationFile.load(out / "SN_0042.cal.json")
    assert cal.record.serial == "SN 0042" and cal.record.operator == "A. Tester"
    assert cal.result.method == "dynamic"
    run = read_run(out / "SN_0042-dynamic-run.csv")
    assert run.samples == controller.session.results["dynamic"].samples  # the samples the result was made of
    assert run.meta.level_check is not None
    assert CalibrationResult.load(out / "SN_0042-static-result.json").flat()["K_x"] == pytest.approx(static["K_x"])
    assert (out / "SN_0042-dynamic-track.csv").exists()
    # The crash-safe recording made while the run ran, complete, and the same samples as the run.
    recording = read_recording(out / "SN_0042-dynamic-recording")
    assert recording.complete
    assert recording_to_run(recording).samples == pytest.approx(run.samples, abs=2)
    assert save.isComplete()


def test_static_only_has_no_comparison_and_estimates_shown(qtbot, window):
    results = drive_to_results(qtbot, window, ("static",))
    panel = window.results
    assert not panel.views.isTabVisible(panel.views.indexOf(panel.side_by_side))
    rows = table_cells(panel.estimates)
    assert {r[0] for r in rows} == {"static"}
    assert panel.verdicts.keys() == {"static"} == results.verdicts.keys()
    # Live plots got the run: the redraw timer copied the buffer out.
    window.redraw()
    x, y = window.traces.curves[0].getData()
    assert len(x) > 0


def test_dynamic_only_draws_converging_estimates(qtbot, window):
    drive_to_results(qtbot, window, ("dynamic",), accuracy="30 mg", shortest=True)
    window.tabs.setCurrentWidget(window.estimate_plots)
    window.redraw(force=True)
    centre, upper, lower = window.estimate_plots.curves["W0_x"]
    t, v = centre.getData()
    _, hi = upper.getData()
    _, lo = lower.getData()
    assert len(t) > 100 and np.all(hi >= lo)
    spans = window.controller.estimates.regime_spans()
    assert [s[2] for s in spans] == ["I", "II"]
    assert 10.0 <= spans[0][1] < 11.5  # regime I: the 10 s still, until the smooth start passes 0.5 deg/s


def test_dynamic_runs_the_shortest_plan_for_the_accuracy(qtbot, window):
    from triadcal.app.session.planning import level_sigma, planning_config
    from triadcal.estimator.plan_optimise import parse_requirements, seed_law_plan

    drive_to_results(qtbot, window, ("dynamic",), accuracy="30 mg", plan="shortest")
    controller = window.controller
    procedures = window.wizard.page_by_name("procedures")
    comparison = procedures.comparison
    best = comparison.shortest.law
    assert comparison.shortest.met and controller.settings.dynamic_law == best
    assert controller.devices.limits.violations(best) == []
    # Shorter than the seed's law cut to its own requirement (dR's at its lower rate) at the same confidence.
    settings, rate = controller.settings, controller.devices.sample_rate_hz
    config = planning_config(settings, best, rate, controller.noise_mg)
    seed = seed_law_plan(config, parse_requirements(comparison.seed_requirement), settings.coverage_k,
                         level_sigma_arcmin=level_sigma(settings))
    assert best.duration_s < seed.law.duration_s
    # Both plans side by side in the table: durations, then the predicted sigmas.
    first = [procedures.table.item(0, c).text() for c in range(5)]
    assert first[3].endswith(f"= {comparison.seed.law.duration_s:.1f}")
    assert first[4].endswith(f"= {best.duration_s:.1f}")
    # The stand ran that trajectory: its duration, and its swing of lambda1 rather than the seed's 360 deg.
    run = recording_to_run(read_recording(controller.session.recordings["dynamic"]))
    assert run.t[-1] == pytest.approx(best.duration_s, abs=2.0 / rate)
    planned = np.abs(best.evaluate(run.t).angle[:, 0]).max()  # A1, or less when the plan ends before its peak
    assert planned > np.radians(20.0)
    assert np.abs(run.angles_rad[:, 0]).max() == pytest.approx(planned, abs=np.radians(0.5))


def test_the_search_for_the_shortest_plan_can_be_aborted(qtbot, window, connected):
    controller = window.controller
    connected(controller)
    procedures = window.wizard.page_by_name("procedures")
    procedures.search_population = 5  # the first generation before the first look at the abort: small
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(procedures.search_button, Qt.LeftButton)
        controller.abort()
    assert blocker.args == ["shortest plan", False, "aborted"]
    assert procedures.comparison is None and not procedures.use_shortest.isEnabled()
    assert procedures.plans()[1] == procedures.seed_law()
