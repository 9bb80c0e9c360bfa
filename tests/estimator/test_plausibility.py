"""A run that is no triad's readings in gravity is refused before a method turns it into NaN or nonsense."""
from __future__ import annotations

from dataclasses import replace

import pytest

from triadcal.app.cli import main
from triadcal.estimator.dwell import CalibrationInputError
from triadcal.estimator.plausibility import check_run
from triadcal.estimator.runfile import read_run, write_run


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
