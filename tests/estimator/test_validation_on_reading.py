"""Result and calibration files are validated when read: one line naming the defect, never a traceback."""
from __future__ import annotations

import json
from datetime import UTC, datetime

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.calfile_hash import content_sha256
from triadcal.estimator.model import TriadParams, sensor_output
from triadcal.estimator.results import CalibrationResult, ResultFileError, parameter_set_from_model
from triadcal.estimator.runfile import RunData, RunMeta, write_run

TRIAD = TriadParams(K=[174.0, 172.0, 176.0], W0=[1500.0, 1490.0, 1510.0])


def result_doc(triad=TRIAD):
    values = parameter_set_from_model(triad)
    sigma = parameter_set_from_model(TriadParams(K=[0.1] * 3, W0=[0.2] * 3))
    return CalibrationResult("static", values, sigma, 100.0, 1000).to_json()


def calibration_doc(triad=TRIAD):
    clock = lambda: datetime(2026, 12, 13, 20, 0, tzinfo=UTC)  # noqa: E731
    result = CalibrationResult.from_json(result_doc(triad))
    return CalibrationFile(result, CalibrationRecord.now("SN-1", "op", "stand", clock=clock)).to_json()


def write(path, doc):
    """The document as a file; a calibration file sealed anew, as if written so (a hash never hides a defect)."""
    if "calibration" in doc:
        doc["calibration"]["content_sha256"] = content_sha256(doc, "calibration")
    path.write_text(json.dumps(doc))
    return path


def test_a_valid_result_and_calibration_file_load(tmp_path):
    assert CalibrationResult.load(write(tmp_path / "r.json", result_doc())).values.K_mV_per_g[1] == 172.0
    assert CalibrationFile.load(write(tmp_path / "c.json", calibration_doc())).record.serial == "SN-1"


@pytest.mark.parametrize("change, message", [
    (lambda d: d["sigma"].update(K_mV_per_g=[0.1, -0.1, 0.1]), "key 'sigma': K_y negative"),
    (lambda d: d.update(K_mV_per_g=[0, 174, 174]), "the scale factor of axis x is zero"),
    (lambda d: d.update(notes=5), "key 'notes' must be a list of strings, got 5"),
    (lambda d: d.update(notes=["fine", 3]), "key 'notes' must be a list of strings"),
])
def test_a_bad_result_is_refused_on_reading(tmp_path, change, message):
    doc = result_doc()
    change(doc)
    with pytest.raises(ResultFileError, match=message):
        CalibrationResult.load(write(tmp_path / "r.json", doc))


def test_json_nested_100k_deep_is_one_line(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ResultFileError, match="deep.json: nested too deeply"):
        CalibrationResult.load(path)


def test_a_date_that_is_no_time_is_refused(tmp_path):
    doc = calibration_doc()
    doc["calibration"]["date_utc"] = "yesterday"
    with pytest.raises(ResultFileError, match="'calibration.date_utc' is 'yesterday' is not an ISO 8601 UTC date"):
        CalibrationFile.load(write(tmp_path / "c.json", doc))


def test_a_singular_misalignment_is_refused(tmp_path):
    doc = calibration_doc()
    one_rad = 10800.0 / np.pi  # arcmin: rows 1 and 2 of M both become (1, 1, 0), two axes folded onto one
    doc["misalignment_arcmin"].update(alpha_x=one_rad, alpha_y=-one_rad)
    with pytest.raises(ResultFileError, match="alpha_x = 3437.75 arcmin: a MEMS triad's misalignment angles"):
        CalibrationFile.load(write(tmp_path / "c.json", doc))


def small_run(triad, f_g):
    n = len(f_g)
    return RunData(np.arange(n) / 100.0, np.zeros((n, 2)), sensor_output(f_g, triad), RunMeta())


def test_apply_refuses_a_nonlinearity_that_makes_the_correction_diverge(tmp_path, capsys):
    doc = calibration_doc()
    doc["nonlinearity_per_g"] = [[5.0, 0, 0], [0, 0, 0], [0, 0, 0]]
    cal = write(tmp_path / "cal.json", doc)
    write_run(tmp_path / "run.csv", small_run(TRIAD, np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]] * 10)))
    assert main(["apply", str(cal), str(tmp_path / "run.csv"), "-o", str(tmp_path / "out.csv")]) == 2
    err = capsys.readouterr().err
    assert "makes the correction diverge at sample 2" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out.csv").exists()


def test_apply_still_corrects_a_small_nonlinearity(tmp_path):
    nl = np.array([[1e-3, 2e-4, 0], [0, -1e-3, 0], [3e-4, 0, 5e-4]])
    triad = TriadParams(K=TRIAD.K, W0=TRIAD.W0, nonlinearity=nl)
    f = np.array([[0.0, 0.0, 1.0], [0.6, 0.8, 0.0], [-1.0, 0.0, 0.0]])
    cal = CalibrationFile(CalibrationResult.from_json(result_doc(triad)), CalibrationRecord.now("SN", "", ""))
    np.testing.assert_allclose(cal.apply(sensor_output(f, triad)), f, atol=1e-9)
