"""The virtual lab against the truth, the requirements calculator dialog, the plugin list, the profile."""
import pytest
from PySide6.QtCore import Qt

from triadcal.app.gui.requirements_dialog import RequirementsDialog
from triadcal.app.gui.virtual_lab import VirtualLabDialog
from triadcal.app.session.profile import ProfileError, load_profile


def test_virtual_lab_runs_both_methods_against_the_truth(qtbot, window):
    lab = VirtualLabDialog(window.controller, window)
    qtbot.addWidget(lab)
    lab.preset.setCurrentText("table4-exp2")
    rows = {lab.truth_table.item(r, 0).text(): r for r in range(lab.truth_table.rowCount())}
    assert float(lab.truth_table.item(rows["δψ"], 1).text()) == pytest.approx(-60.0)  # Table 4, experiment 2
    lab.truth_table.item(rows["dK y"], 1).setText("2.5")  # the engineer sets a truth of her own
    lab.truth_table.item(rows["dR z"], 1).setText("12.0")
    lab.rate.setValue(200.0)
    lab.dwell.setValue(8.0)
    # The lab's chain of jobs (connect, read the level, calibrate): its end is the calibration's, or a failure.
    with qtbot.waitSignal(window.controller.job_finished, timeout=300_000,
                          check_params_cb=lambda name, ok, message: name == "calibration" or not ok) as blocker:
        qtbot.mouseClick(lab.run_button, Qt.LeftButton)
    assert blocker.args[1], blocker.args[2]
    results = window.controller.session.results
    assert set(results) == {"static", "static corrected", "dynamic", "truth"}
    truth, dynamic, sigma = results["truth"].flat(), results["dynamic"].flat(), results["dynamic"].flat_sigma()
    assert truth["K_y"] == pytest.approx(174.0 * 1.025) and truth["dR_z"] == pytest.approx(12.0)
    assert abs(dynamic["K_y"] - truth["K_y"]) < 5 * sigma["K_y"]
    for name in ("W0_y", "K_x", "beta_x", "delta_psi", "delta_theta_c"):
        assert abs(dynamic[name] - truth[name]) < 5 * sigma[name], name
    # The static method assumes a level stand (eq. 6: d(beta_x) = -dtheta_c): with dtheta_c = 30' its beta_x
    # is off by far more than the dynamic one's sigma; its combined uncertainty (type B from the
    # levelling, METHOD.md section 10) now covers that error instead of hiding it.
    static_error = abs(results["static"].flat()["beta_x"] - truth["beta_x"])
    assert static_error > 10 * sigma["beta_x"]
    assert static_error < 3 * results["static"].flat_sigma()["beta_x"]
    assert static_error > 5 * abs(dynamic["beta_x"] - truth["beta_x"])
    header = [window.results.comparison.horizontalHeaderItem(c).text()
              for c in range(window.results.comparison.columnCount())]
    assert header[2:6] == ["static", "static corrected", "dynamic", "truth"]
    assert "fixture offset" in window.results.lever_arm.text()
    # The device panel shows what the lab connected: its scenario, not the profile's.
    window.device_panel.kind_shown.setCurrentText("module")
    assert window.device_panel.settings.values()["preset"] == "table4-exp2"
    assert "connected: stand: sim" in window.device_panel.status.text()


def test_virtual_lab_names_a_bad_truth_cell(qtbot, window):
    lab = VirtualLabDialog(window.controller, window)
    qtbot.addWidget(lab)
    lab.truth_table.item(0, 1).setText("ten")
    assert not lab.run()
    assert lab.status.text() == "truth of dW0 x: not a number: 'ten'"
    assert not window.controller.busy


def test_requirements_dialog_shows_table_2(qtbot):
    dialog = RequirementsDialog()
    qtbot.addWidget(dialog)
    values = {dialog.table.item(r, 0).text(): dialog.table.item(r, 1).text() for r in range(dialog.table.rowCount())}
    assert values["stand levelling dpsi (dtheta)"] == "2"
    assert values["misalignment dalpha"] == "4"
    dialog.accuracy.setValue(30.0)  # a coarser class allows a coarser stand
    values = {dialog.table.item(r, 0).text(): dialog.table.item(r, 1).text() for r in range(dialog.table.rowCount())}
    assert values["stand levelling dpsi (dtheta)"] == "6"


def test_plugin_list_and_profile(window, tmp_path):
    items = [window.plugin_list.topLevelItem(i) for i in range(window.plugin_list.topLevelItemCount())]
    assert {i.text(0): i.text(3) for i in items} == {"sim": "loaded", "level_manual": "loaded"}
    assert load_profile("sim").devices["stand"].device == "sim"
    bad = tmp_path / "bad.json"
    bad.write_text('{"stand": {"device": "sim"}}')
    with pytest.raises(ProfileError, match="bad.json: key 'module'"):
        load_profile(str(bad))


def test_gui_command_rejects_a_missing_profile(capsys):
    from triadcal.app.cli import main

    assert main(["gui", "--profile", "no-such-profile"]) == 2
    assert "no such profile" in capsys.readouterr().err


def test_plain_triadcal_and_gui_command_open_the_app(monkeypatch):
    import triadcal.app.gui.app
    from triadcal.app.cli import main

    calls = []
    monkeypatch.setattr(triadcal.app.gui.app, "run_gui",
                        lambda profile, instant=None: calls.append((profile, instant)) or 0)
    assert main([]) == 0
    assert main(["gui", "--profile", "sim", "--instant"]) == 0
    assert calls == [("sim", None), ("sim", True)]
