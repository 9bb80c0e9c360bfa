"""Every calibration is held to a MEMS triad's physical bounds and to the content hash it carries
when it is read: one line naming the file and the parameter, never a correction of absurd values."""
from __future__ import annotations

import json
from datetime import UTC, datetime

import numpy as np
import pytest

from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.model import ARCMIN, TriadParams
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.results import CalibrationResult, ResultFileError, nominal_extra, parameter_set_from_model

# Table 5's standard result (ADXL325 on SDA-15), the largest angle 2 deg 23'
TABLE5 = TriadParams(K=[171.5, 175.8, 174.7], W0=[1504.2, 1500.2, 1495.5], alpha_y=-30 * ARCMIN,
                     beta_z=30 * ARCMIN, alpha_x=15 * ARCMIN, gamma_z=72 * ARCMIN, beta_x=10 * ARCMIN,
                     gamma_y=143 * ARCMIN)
COUNTS = Nominal(K=(3480.0,) * 3, W0=(0.0,) * 3, output_unit="counts")
SEED = Nominal()
CLOCK = lambda: datetime(2026, 12, 13, 20, 0, tzinfo=UTC)  # noqa: E731


def result_doc(triad=TABLE5, nominal: Nominal | None = SEED, method="static"):
    extra = {} if nominal is None else nominal_extra(nominal)
    sigma = parameter_set_from_model(TriadParams(K=[0.1] * 3, W0=[0.2] * 3))
    return CalibrationResult(method, parameter_set_from_model(triad), sigma, 100.0, 1000, extra=extra).to_json()


def calibration_doc(**kwargs):
    result = CalibrationResult.from_json(result_doc(**kwargs))
    return CalibrationFile(result, CalibrationRecord.now("SN-1", "op", "SDA-15", clock=CLOCK)).to_json()


def write(path, doc):
    path.write_text(json.dumps(doc))
    return path


def test_table5s_calibration_is_within_the_bounds_and_loads_with_its_hash(tmp_path):
    cal = CalibrationFile.load(write(tmp_path / "cal.json", calibration_doc()))
    assert cal.hashed and cal.unhashed_note("cal.json") is None
    assert cal.result.values.K_mV_per_g == (171.5, 175.8, 174.7)


@pytest.mark.parametrize("edit, named", [
    (lambda d: d["misalignment_arcmin"].update(alpha_x=1e6), "alpha_x = 1e+06 arcmin"),
    (lambda d: d["misalignment_arcmin"].update(gamma_z=-301.0), "gamma_z = -301 arcmin"),
    (lambda d: d.update(K_mV_per_g=[174.0, -174.0, 174.0]), "K_y = -174"),
    (lambda d: d.update(K_mV_per_g=[174.0, 174.0, 250.0]), "K_z = 250 mV/g is 1.44 times the nominal 174"),
    (lambda d: d.update(W0_mV=[1500.0, 1500.0 + 3 * 174, 1500.0]), "W0_y = 2022 mV is 3 g from the nominal 1500"),
    (lambda d: d.update(K_mV_per_g=[0.81 * 174, 174.0, 1.24 * 174]), "condition 1.53"),
])
def test_an_absurd_calibration_file_is_refused_naming_file_and_parameter(tmp_path, edit, named):
    doc = calibration_doc()
    edit(doc)
    with pytest.raises(ResultFileError, match="cal.json: ") as refused:
        CalibrationFile.load(write(tmp_path / "cal.json", doc))
    assert named in str(refused.value) and "\n" not in str(refused.value)


def test_a_counts_scale_200_against_3480_is_refused_with_or_without_the_nominal(tmp_path):
    """K = 200 counts/g for a 3480 counts/g module: |f| of the module at rest would read 17.4 g."""
    triad = TriadParams(K=[3480.0, 3485.0, 200.0], W0=[0.0, 10.0, -5.0])
    with pytest.raises(ResultFileError, match=r"K_z = 200 counts/g is 0\.0575 times the nominal 3480"):
        CalibrationFile.load(write(tmp_path / "a.json", _edited(calibration_doc(), triad, COUNTS)))
    dynamic = _edited(calibration_doc(method="dynamic", nominal=None), triad, None)
    with pytest.raises(ResultFileError, match=r"K_z = 200 .* the median of the three axes"):
        CalibrationFile.load(write(tmp_path / "b.json", dynamic))


def _edited(doc, triad, nominal):
    """The document with other values, as a hand edit leaves it (its hash no longer matches)."""
    doc.update(parameter_set_from_model(triad).to_json())
    doc.pop("nominal", None)
    doc.pop("output_unit", None)
    doc.update({} if nominal is None else nominal_extra(nominal))
    return doc


def test_a_result_file_that_would_become_a_calibration_is_held_to_the_same_bounds(tmp_path):
    doc = result_doc()
    doc["misalignment_arcmin"]["beta_x"] = 2000.0
    with pytest.raises(ResultFileError, match="r.json: beta_x = 2000 arcmin"):
        CalibrationResult.load(write(tmp_path / "r.json", doc))
    truth = result_doc(method="truth")
    truth["misalignment_arcmin"]["beta_x"] = 2000.0  # a simulator's truth makes no calibration
    assert CalibrationResult.load(write(tmp_path / "t.json", truth)).values.misalignment_arcmin["beta_x"] == 2000.0


def test_a_calibration_made_from_an_absurd_result_is_refused_before_it_is_written():
    values = parameter_set_from_model(TriadParams(K=TABLE5.K, W0=TABLE5.W0, alpha_x=10.0))  # 10 rad
    result = CalibrationResult("dynamic", values, None, 100.0, 1000)
    with pytest.raises(ResultFileError, match="calibration of SN-1: alpha_x = 34377.5 arcmin"):
        CalibrationFile(result, CalibrationRecord.now("SN-1", "", ""))


def test_a_plausible_edit_is_refused_by_the_content_hash(tmp_path):
    doc = calibration_doc()
    doc["K_mV_per_g"][0] = 171.6
    with pytest.raises(ResultFileError, match="cal.json: key 'calibration.content_sha256' does not match"):
        CalibrationFile.load(write(tmp_path / "cal.json", doc))
    doc = calibration_doc()
    doc["calibration"]["firmware"]["C"][0][0] *= 1.01  # never read back, but what a firmware would be given
    with pytest.raises(ResultFileError, match="does not match"):
        CalibrationFile.load(write(tmp_path / "cal.json", doc))


def test_a_file_without_a_hash_loads_with_a_note(tmp_path):
    doc = calibration_doc()
    del doc["calibration"]["content_sha256"]
    cal = CalibrationFile.load(write(tmp_path / "old.json", doc))
    assert not cal.hashed
    assert "old.json carries no content hash" in cal.unhashed_note("old.json")


def _as_jsonb_rewrites(value):
    """What PostgreSQL's JSONB does to numbers: -0.0 becomes 0, an integral float an integer."""
    if isinstance(value, dict):
        return {k: _as_jsonb_rewrites(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_as_jsonb_rewrites(v) for v in value]
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def test_the_hash_survives_a_database_that_rewrites_numbers(tmp_path):
    doc = calibration_doc(triad=TriadParams(K=[174.0, 175.0, 173.0], W0=[1500.0, 1500.0, 1500.0]))
    doc["duration_s"] = -0.0
    doc["calibration"]["content_sha256"] = None
    doc = CalibrationFile.from_json(doc).to_json()  # sealed with -0.0 and integral floats
    rewritten = _as_jsonb_rewrites(doc)
    assert rewritten["K_mV_per_g"] == [174, 175, 173] and isinstance(rewritten["K_mV_per_g"][0], int)
    assert str(rewritten["duration_s"]) == "0"
    assert CalibrationFile.from_json(rewritten, "record").hashed


def test_the_bounds_function_names_nothing_for_a_seed_module():
    from triadcal.estimator.cal_bounds import calibration_problem

    assert calibration_problem(parameter_set_from_model(TABLE5), Nominal()) is None
    assert calibration_problem(parameter_set_from_model(TABLE5), None) is None
    assert np.isfinite(CalibrationFile.from_json(calibration_doc()).firmware().C).all()
