"""A multi-module session folder in the window: opened (calibrated in a worker), a row per
module within a few sigma of its truth, the shared stand errors, and Save's files."""
import math
from dataclasses import replace

import numpy as np
import pytest
from PySide6.QtCore import Qt

from triadcal.app.cli import main
from triadcal.app.gui.wizard.session_page import EXAMPLE_FIXTURE
from triadcal.app.history import HistoryStore
from triadcal.app.session.multi_module import MODULE_COLUMNS
from triadcal.app.userdirs import history_db_path
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.fixture_file import read_fixture, write_fixture
from triadcal.estimator.multi.stand_result import StandResult
from triadcal.estimator.results import STAND_KEYS, CalibrationResult
from triadcal.estimator.simulate import preset

JOB_TIMEOUT_MS = 60_000
MODULES = ("SN-1", "SN-2", "SN-3")
# Short but whole: the still phases and the oscillation at 200 Hz (about 10 s to calibrate).
SHORT = ["--rate-hz", "200", "--still-s", "2", "--oscillation-s", "12"]


@pytest.fixture(scope="module")
def session_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("multi") / "session"
    assert main(["simulate", "--modules", str(len(MODULES)), "--seed", "4", "--out", str(folder), *SHORT]) == 0
    return folder


def open_and_wait(qtbot, window, path):
    with qtbot.waitSignal(window.controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert window.open_path(path)
    name, ok, message = blocker.args
    assert ok, f"{name}: {message}"


def errors_in_sigma(result: CalibrationResult, truth: CalibrationResult) -> dict[str, float]:
    values, sigma, true = result.flat(), result.flat_sigma(), truth.flat()
    return {n: abs(values[n] - true[n]) / sigma[n] for n in values
            if values[n] is not None and true.get(n) is not None and sigma.get(n)}


def test_a_session_opens_with_a_row_per_module_near_its_truth_and_saves_per_module(qtbot, window, session_folder,
                                                                                  tmp_path):
    open_and_wait(qtbot, window, session_folder)
    modules = window.controller.session.modules
    view = window.results.session_view
    assert window.tabs.currentWidget() is window.results and view.isVisible()
    assert [view.modules.item(r, 0).text() for r in range(view.modules.rowCount())] == list(MODULES)
    assert view.modules.columnCount() == 2 + len(MODULE_COLUMNS)
    assert set(window.results.verdicts) == set(MODULES)
    for serial in MODULES:
        truth = CalibrationResult.load(session_folder / "truth" / f"{serial}.json")
        worst = max(errors_in_sigma(modules.module_result(serial), truth).items(), key=lambda kv: kv[1])
        assert worst[1] < 4, f"{serial}: {worst[0]} is {worst[1]:.1f} sigma from its truth"
    stand, truth_stand = modules.result.stand, truth.values.stand
    for key in STAND_KEYS:
        assert abs(stand.values[key] - truth_stand[key]) < 3 * stand.sigma[key], key
    assert [view.stand.item(r, 0).text() for r in range(3)] == ["δψ", "δθc", "δλ2"]
    # The module selector shows that module's verdicts in detail.
    view.choice.setCurrentText("SN-2")
    assert "module SN-2, dynamic" in window.results.summary.text()

    # File > Save: without a stand the wizard goes from the session step (the operator) to Save.
    window.show_wizard()
    window.wizard.currentPage().operator.setText("op")
    window.show_save_step()
    save = window.wizard.currentPage()
    assert save.source.currentText() == "dynamic"
    out = tmp_path / "saved"
    save.folder.setText(str(out))
    with qtbot.waitSignal(window.controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(save.save_button, Qt.LeftButton)
    assert blocker.args[1], blocker.args[2]
    expected = {f"{s}{suffix}" for s in MODULES for suffix in ("-dynamic-result.json", ".cal.json")}
    assert {p.name for p in out.iterdir()} == expected | {"stand.json", "session-report.pdf"}
    assert StandResult.load(out / "stand.json").modules == MODULES
    with HistoryStore(str(history_db_path())) as store:
        assert all(len(store.calibrations(s)) == 1 for s in MODULES)
    assert not math.isnan(CalibrationResult.load(out / "SN-3-dynamic-result.json").values.stand["delta_psi_arcmin"])


def test_the_session_step_takes_a_fixture_and_the_run_records_estimates_live_and_calibrates_its_modules(
        qtbot, window, tmp_path, connected):
    fixture = read_fixture(EXAMPLE_FIXTURE)
    two = Fixture(fixture.serials[:2], fixture.R_nominal_mm[:2], "two of the example's")
    write_fixture(tmp_path / "two.json", two)
    window.show_wizard()
    step = window.wizard.currentPage()
    step.operator.setText("op")
    step.serial.setText("platter")
    step.fixture.setText(str(tmp_path / "two.json"))
    assert step.validatePage() and window.controller.settings.fixture_path == tmp_path / "two.json"
    controller = window.controller
    connected(controller)
    law = preset("table4-exp1", np.random.default_rng(0)).trajectory
    controller.settings.dynamic_law = replace(law, oscillation_s=12.0, still_s=2.0)
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert controller.run_procedures(("dynamic",))
    assert blocker.args[1], blocker.args[2]
    modules = controller.session.modules
    assert modules.serials == two.serials
    assert window.results.session_view.modules.rowCount() == 2
    folder = modules.session.folder
    for serial in two.serials:
        truth = CalibrationResult.load(folder / "truth" / f"{serial}.json")
        worst = max(errors_in_sigma(modules.module_result(serial), truth).items(), key=lambda kv: kv[1])
        assert worst[1] < 4, f"{serial}: {worst[0]} is {worst[1]:.1f} sigma from its truth"
    assert any("sampled by the simulated module only" in line for line in window.log_view.lines())
    # Recorded as one session: one recording of both triads' outputs, then the session folder.
    assert (folder.parent / "recording" / "footer.json").exists() and folder.name == "session"
    # Each triad's filter ran live, and the run panel chooses whose estimates the plots show.
    live = controller.module_estimates
    assert list(live) == list(two.serials) and all(len(track.arrays()[0]) > 10 for track in live.values())
    panel = window.run_panel
    assert panel.module.isVisibleTo(window) and [panel.module.itemText(k) for k in range(panel.module.count())] \
        == list(two.serials)
    assert controller.estimates is live[two.serials[0]]
    panel.module.setCurrentText(two.serials[1])
    assert controller.estimates is live[two.serials[1]]
    # The live estimates end near the calibrated ones: the same data, the live filter's pass.
    final = modules.module_result(two.serials[1]).flat()
    _, _, values, sigma = live[two.serials[1]].last()
    for name in ("W0_x", "K_y", "delta_psi"):
        assert abs(values[name] - final[name]) < 3 * sigma[name], name
    # One parameter across the modules: a curve per module, each ending at its track's last estimate.
    plots = window.module_plots
    window.tabs.setCurrentWidget(plots)
    plots.parameter.setCurrentIndex(plots.parameter.findData("dR_x"))
    window.redraw(force=True)
    assert list(plots.curves) == list(two.serials)
    for serial, (centre, upper, lower) in plots.curves.items():
        x, y = centre.getData()
        _, _, values, sigma = live[serial].last()
        assert x[-1] == pytest.approx(live[serial].arrays()[0][-1])
        assert y[-1] == pytest.approx(values["dR_x"])
        assert upper.getData()[1][-1] - lower.getData()[1][-1] == pytest.approx(2 * sigma["dR_x"])
    # The stand's rows are the session's fused estimate: one curve's values for every module.
    plots.parameter.setCurrentIndex(plots.parameter.findData("delta_psi"))
    first, second = (plots.curves[s][0].getData()[1] for s in two.serials)
    assert len(first) > 10 and np.allclose(first, second, rtol=1e-9, atol=0.0)


def test_opening_a_session_shows_modules_done_and_abort_ends_it(qtbot, window, session_folder):
    c = window.controller
    seen = []

    def abort_after_the_first(what, done, total, unit):
        seen.append((done, total, unit))
        if done >= 1:
            c.abort()

    c.progress.connect(abort_after_the_first)
    with qtbot.waitSignal(c.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert window.open_path(session_folder)
    assert blocker.args == ["open", False, "aborted"]
    assert seen[-1][0] < len(MODULES) and {unit for *_, unit in seen} == {"modules"}
    assert c.session.modules is None
