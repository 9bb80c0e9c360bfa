"""A run that is no triad's readings in gravity is refused before a method turns it into NaN or nonsense."""
from __future__ import annotations

from dataclasses import replace

import pytest

from triadcal.app.cli import main
from triadcal.estimator.dwell import CalibrationInputError, find_dwells
from triadcal.estimator.plausibility import check_run
from triadcal.estimator.runfile import read_run, write_run
from triadcal.estimator.scalar import calibrate_scalar
from triadcal.estimator.static import calibrate_static


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp1")
    assert main(["simulate", "--preset", "static-12", "--seed", "2", "--out", str(out)]) == 0
    return read_run(out / "run.csv")


def test_a_clean_simulated_run_passes_without_warnings(simulated):
    assert check_run(simulated) == []


def test_one_absurd_cell_is_refused_naming_row_and_column(simulated):
    outputs = simulated.outputs.copy()
    outputs[1234, 2] = 1e300
    with pytest.raises(CalibrationInputError, match=r"row 1236, column wz_mV: 1e\+300 mV is .* not a reading"):
        check_run(replace(simulated, outputs=outputs))


def test_half_the_rows_in_volts_are_refused_with_the_reason(simulated):
    outputs = simulated.outputs.copy()
    outputs[::2] /= 1000.0
    with pytest.raises(CalibrationInputError, match=r"of \d+ samples \(the first at row 2\) read .*\(V instead of mV"):
        check_run(replace(simulated, outputs=outputs))


def test_a_few_implausible_samples_are_a_warning(simulated):
    outputs = simulated.outputs.copy()
    outputs[100:110] += 1000.0  # a knock: 5.7 g for 10 samples
    warnings = check_run(replace(simulated, outputs=outputs))
    assert len(warnings) == 1 and warnings[0].startswith("10 of ")


@pytest.mark.parametrize("method", ["static", "scalar", "dynamic"])
def test_calibrate_refuses_a_run_with_a_1e300_cell_and_writes_nothing(simulated, tmp_path, capsys, method):
    outputs = simulated.outputs.copy()
    outputs[500, 0] = 1e300
    write_run(tmp_path / "run.csv", replace(simulated, outputs=outputs))
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", method, "-o", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "row 502, column wx_mV" in err
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("method", ["static", "dynamic"])
def test_calibrate_refuses_a_run_with_half_the_rows_in_volts_and_writes_nothing(simulated, tmp_path, capsys, method):
    # Before: static K_x = -79.4 mV/g and dynamic K = -524777, both with exit 0.
    outputs = simulated.outputs.copy()
    outputs[::2] /= 1000.0
    write_run(tmp_path / "run.csv", replace(simulated, outputs=outputs))
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", method, "-o", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "39300 of 78600 samples (the first at row 2)" in err
    assert "(V instead of mV?)" in err and not (tmp_path / "r.json").exists()


def _dwell_changed(run, change):
    """The run with `change(outputs)` applied to the rows of its fourth dwell; that dwell."""
    dwell = find_dwells(run, detector="angles")[3]
    outputs = run.outputs.copy()
    change(outputs[dwell.start:dwell.stop])
    return replace(run, outputs=outputs), dwell


def test_clean_fits_sit_on_the_dwell_means_within_the_noise(simulated):
    for result in (calibrate_static(simulated), calibrate_scalar(simulated)):
        assert not any("misses the fit" in note for note in result.notes), result.notes


def _half_in_volts(rows):
    rows[:len(rows) // 2] /= 1000.0


def test_half_a_dwell_in_volts_passes_the_run_check_and_is_refused_by_the_fit(simulated, tmp_path, capsys):
    run, dwell = _dwell_changed(simulated, _half_in_volts)
    assert len(check_run(run)) == 1  # 3.7 % of the samples: alone only a warning
    write_run(tmp_path / "run.csv", run)
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "static", "-o", str(tmp_path / "r.json")]) == 2
    warning, error = capsys.readouterr().err.strip().splitlines()  # the run check's warning, then the refusal
    assert warning.startswith("warning: run.csv: 2937 of 78600 samples")
    rows = f"rows {dwell.start + 2}-{dwell.stop + 1}"
    assert error.startswith(f"triadcal calibrate: error: run.csv: dwell 4 of 12 ({rows}")
    assert "misses the fit by" in error and "rows in another unit" in error
    assert not (tmp_path / "r.json").exists()


def test_the_scalar_fit_refuses_half_a_dwell_in_volts_too(simulated):
    run, _ = _dwell_changed(simulated, _half_in_volts)
    with pytest.raises(CalibrationInputError, match=r"^dwell 4 of 12 .*: \|f\| misses the fit by 6.8\d*e\+03 mg"):
        calibrate_scalar(run)


def test_a_dwell_off_by_30_mg_is_a_warning_in_the_result(simulated):
    # 30 mg on x at one of 12 dwells: the fit spreads it, so the dwell misses by about half of it,
    # tens of times the 1 mg its 5900 samples of 15 mg noise and the model explain.
    def offset(rows):
        rows[:, 0] += 0.030 * 174.0

    run, _ = _dwell_changed(simulated, offset)
    warnings = [n for n in calibrate_static(run).notes if "misses the fit" in n]
    assert len(warnings) == 1 and warnings[0].startswith("dwell 4 of 12") and "the x output" in warnings[0]
    missed_mg = float(warnings[0].split("misses the fit by ")[1].split(" mg")[0])
    assert 10.0 < missed_mg < 30.0
