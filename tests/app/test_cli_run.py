"""`triadcal run`: a whole session without a window, on the engine the window runs."""
import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.simulate import preset


@pytest.fixture(autouse=True)
def per_user_folders(tmp_path, monkeypatch):
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "home"))


def test_a_session_on_the_simulated_devices_writes_what_the_wizard_saves_and_ends_with_the_verdicts(
        tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", "--serial", "SN 3", "--operator", "A. Tester", "--procedures", "dynamic",
                 "--oscillation-s", "40", "--levelled-within", "2", "--out", str(out), "--instant"]) == 0
    names = {p.name for p in out.iterdir()}
    # The wizard's Save of a dynamic session (tests/gui/test_wizard.py): results, calibration file, report,
    # the run in the run format, its recording and the filter's track.
    assert names == {"SN_3-dynamic-result.json", "SN_3.cal.json", "SN_3-report.pdf", "SN_3-dynamic-run.csv",
                     "SN_3-dynamic-run.json", "SN_3-dynamic-recording", "SN_3-dynamic-track.csv"}
    calibration = CalibrationFile.load(out / "SN_3.cal.json")
    assert calibration.record.serial == "SN 3" and calibration.record.operator == "A. Tester"
    # The sim profile's stand and triad (Table 4, experiment 1): the dynamic filter finds the stand's levelling.
    truth = preset("table4-exp1", np.random.default_rng(0)).truth.as_result().flat()
    result = CalibrationResult.load(out / "SN_3-dynamic-result.json")
    assert abs(result.flat()["delta_psi"] - truth["delta_psi"]) < 4 * result.flat_sigma()["delta_psi"]
    captured = capsys.readouterr()
    assert captured.out.splitlines()[0].startswith("dynamic: ")  # the verdict table on stdout
    for line in ("connect...", "stream check...", "home...", "level reading...", "calibration...", "save..."):
        assert line in captured.err
    assert "\r" not in captured.err  # no progress bar when stderr is not a terminal


def test_an_unknown_procedure_is_refused_in_one_line_before_any_device_moves(tmp_path, capsys):
    assert main(["run", "--serial", "SN 1", "--procedures", "dynamic,spin", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["triadcal run: error: --procedures: spin; choose from static, dynamic"]
    assert not (tmp_path / "o").exists()
