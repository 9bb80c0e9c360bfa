"""The calibration file: round trip, the firmware form as the exact inverse of the model."""
import json
from dataclasses import replace
from datetime import UTC, datetime

import numpy as np
import pytest

from triadcal.estimator.calfile import CALIBRATION_FORMAT, CalibrationFile, CalibrationRecord, FirmwareCorrection
from triadcal.estimator.model import ARCMIN, TriadParams, sensor_output
from triadcal.estimator.results import CalibrationResult, ResultFileError, parameter_set_from_model
from triadcal.estimator.simulate import random_triad


def make_file(triad, *, method="static", misalignment_override=None):
    values = parameter_set_from_model(triad)
    if misalignment_override:
        values = replace(values, misalignment_arcmin={**values.misalignment_arcmin, **misalignment_override})
    result = CalibrationResult(method, values, None, 100.0, 1000)
    clock = lambda: datetime(2026, 12, 13, 20, 0, 5, 123, tzinfo=UTC)  # noqa: E731
    return CalibrationFile(result, CalibrationRecord.now("SN-0042", "A. Engineer", "SDA-15", clock=clock))


def unit_directions(rng, n):
    d = rng.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_firmware_form_inverts_the_linear_model_exactly():
    rng = np.random.default_rng(1)
    triad = random_triad(rng)
    f = unit_directions(rng, 50) * rng.uniform(0.1, 2.0, (50, 1))
    cal = make_file(triad)
    fw = cal.firmware()
    np.testing.assert_allclose(fw.C @ np.diag(triad.K) @ triad.M, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(fw.apply(sensor_output(f, triad)), f, atol=1e-12)


def test_iterative_correction_removes_the_nonlinearity_and_the_linear_form_states_its_error():
    rng = np.random.default_rng(2)
    nl = rng.normal(0, 2e-3, (3, 3))  # 2 mg at 1 g: larger than a typical MEMS triad's
    triad = replace(random_triad(rng), nonlinearity=nl)
    f = unit_directions(rng, 200) * rng.uniform(0.5, 2.0, (200, 1))
    w = sensor_output(f, triad)
    cal = make_file(triad)
    np.testing.assert_allclose(cal.apply(w), f, atol=1e-10)
    linear_error = np.abs(cal.apply(w, nonlinear=False) - f).max()
    assert linear_error > 1e-3  # the nonlinearity is really there...
    stated = cal.linear_error_at_1g_mg()
    f1 = unit_directions(rng, 2000)
    worst_at_1g = np.abs(cal.apply(sensor_output(f1, triad), nonlinear=False) - f1).max() * 1e3
    # ...and the stated figure is the size of the true worst case at 1 g (taken on 26 directions)
    assert 0.5 * worst_at_1g < stated <= worst_at_1g * 1.02


def test_json_round_trip_keeps_values_record_and_firmware_block(tmp_path):
    rng = np.random.default_rng(3)
    cal = make_file(random_triad(rng))
    path = cal.save(tmp_path / "cal.json")
    doc = json.loads(path.read_text())
    block = doc["calibration"]
    assert block["format"] == CALIBRATION_FORMAT
    assert block["serial"] == "SN-0042" and block["stand"] == "SDA-15" and block["operator"] == "A. Engineer"
    assert block["date_utc"] == "2026-12-13T20:00:05Z"
    assert block["software"]["version"] not in ("", None)
    assert doc["format"] == "accel-triad-result/1" and doc["method"] == "static"
    C = np.array(block["firmware"]["C"])
    np.testing.assert_allclose(C, cal.firmware().C)
    back = CalibrationFile.load(path)
    assert back.record == cal.record
    assert back.result.flat() == cal.result.flat()
    assert "calibration" not in back.result.extra  # the block is not smuggled into the result


def test_unobservable_angles_are_listed_and_taken_as_zero():
    rng = np.random.default_rng(4)
    triad = random_triad(rng)
    cal = make_file(triad, method="scalar",
                    misalignment_override={"alpha_y": None, "beta_z": None, "gamma_z": None})
    assert cal.unobservable == ["alpha_y", "beta_z", "gamma_z"]
    M = cal.triad().M
    assert M[0, 1] == 0 and M[0, 2] == 0 and M[1, 2] == 0
    assert cal.to_json()["calibration"]["unobservable_taken_as_zero"] == ["alpha_y", "beta_z", "gamma_z"]


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("calibration"), "missing key 'calibration'"),
    (lambda d: d["calibration"].update(format="x/9"), "calibration.format"),
    (lambda d: d["calibration"].update(serial=42), "calibration.serial"),
    (lambda d: d.update(K_mV_per_g=[174, None, 174]), "no scale factor or bias"),
    (lambda d: d.update(W0_mV="high"), "W0_mV"),
])
def test_bad_calibration_files_name_the_key(tmp_path, mutate, message):
    doc = make_file(random_triad(np.random.default_rng(5))).to_json()
    mutate(doc)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ResultFileError, match=message) as info:
        CalibrationFile.load(path)
    assert "bad.json" in str(info.value)


def test_firmware_form_of_a_known_matrix():
    # diag(K) M with K = 200 mV/g, alpha_x = 1 arcmin: the inverse to first order is I - the angle
    fw = FirmwareCorrection.from_triad(TriadParams(K=np.full(3, 200.0), W0=np.full(3, 1500.0), alpha_x=ARCMIN))
    assert fw.C[1, 0] == pytest.approx(-ARCMIN / 200.0, rel=1e-6)
    assert fw.C[0, 0] == pytest.approx(1 / 200.0)
