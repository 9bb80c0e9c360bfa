"""A calibration file states the temperature it was made at (issue 26): the run's mean temp_C, or
null when the module reported none; files written before the key still read and verify."""
import json
from datetime import UTC, datetime

import numpy as np
import pytest

from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.calfile_hash import HASH_KEY, content_sha256
from triadcal.estimator.results import CalibrationResult, ResultFileError, parameter_set_from_model
from triadcal.estimator.runfile import RunData, RunMeta
from triadcal.estimator.simulate import TABLE4_TRIAD, triad_from_deviations


def calibration(temperature_C):
    result = CalibrationResult("static", parameter_set_from_model(triad_from_deviations(**TABLE4_TRIAD)), None,
                               100.0, 1000)
    record = CalibrationRecord.now("SN-7", "A. Engineer", "SDA-15", temperature_C=temperature_C,
                                   clock=lambda: datetime(2026, 12, 22, tzinfo=UTC))
    return CalibrationFile(result, record)


def test_the_runs_mean_temperature_is_kept_and_read_back(tmp_path):
    run = RunData(np.arange(4.0), None, np.ones((4, 3)), RunMeta(), np.array([24.0, 24.5, 25.0, 25.5]))
    path = calibration(run.mean_temp_C).save(tmp_path / "cal.json")
    assert json.loads(path.read_text())["calibration"]["temperature_C"] == 24.75
    assert CalibrationFile.load(path).record.temperature_C == 24.75
    unmeasured = calibration(RunData(np.arange(2.0), None, np.ones((2, 3)), RunMeta()).mean_temp_C)
    assert unmeasured.to_json()["calibration"]["temperature_C"] is None


def test_a_file_written_before_the_key_still_verifies(tmp_path):
    doc = calibration(None).to_json()
    del doc["calibration"]["temperature_C"]
    doc["calibration"][HASH_KEY] = content_sha256(doc, "calibration")  # sealed as the older writer sealed it
    (tmp_path / "old.json").write_text(json.dumps(doc))
    assert CalibrationFile.load(tmp_path / "old.json").record.temperature_C is None


def test_a_temperature_that_is_no_number_is_one_line(tmp_path):
    doc = calibration(25.0).to_json()
    doc["calibration"]["temperature_C"] = "warm"
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(ResultFileError, match=r"bad.json: key 'calibration.temperature_C' must be null or a "):
        CalibrationFile.load(tmp_path / "bad.json")
