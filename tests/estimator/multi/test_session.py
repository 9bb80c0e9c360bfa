"""The session format: written and read back, and every defect named in one line."""
import json
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dwell import CalibrationInputError
from triadcal.estimator.dynamic import DynamicOptions
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.fixture_file import FixtureFileError, read_fixture, write_fixture
from triadcal.estimator.multi.joint import ModulePass, combine
from triadcal.estimator.multi.session import read_session, write_session
from triadcal.estimator.multi.simulate import evenly, simulate_session
from triadcal.estimator.multi.stand_result import StandResult
from triadcal.estimator.results import ResultFileError
from triadcal.estimator.runfile import RunFileError
from triadcal.estimator.simulate import preset, with_overrides
from triadcal.resources import resource_dir


@pytest.fixture(scope="module")
def tiny():
    """Three modules, 2 s at 50 Hz: enough for the format, not for a calibration."""
    config = preset("table4-exp1", np.random.default_rng(0))
    config = replace(with_overrides(config, sample_rate_hz=50.0),
                     trajectory=replace(config.trajectory, still_s=1.0, oscillation_s=1.0))
    return simulate_session(config, evenly(config, 3), np.random.default_rng(5))


def test_simulated_modules_share_the_stand_and_differ_in_their_own(tiny):
    runs = list(tiny.runs.values())
    for run in runs[1:]:
        assert np.array_equal(run.t, runs[0].t) and np.array_equal(run.angles_rad, runs[0].angles_rad)
        assert run.meta.level_check == runs[0].meta.level_check is not None
        assert not np.allclose(run.outputs, runs[0].outputs)
    assert len({r.meta.R_nominal_mm for r in runs}) == 3
    assert len({t.values.K_mV_per_g for t in tiny.truths.values()}) == 3
    assert all(t.values.stand == tiny.truths["SN-1"].values.stand for t in tiny.truths.values())


def test_positions_keep_the_radius_and_spread_round_the_platter_axis():
    fixture = Fixture.evenly(4, (133.0, 25.0, 36.0))
    assert fixture.serials == ("SN-1", "SN-2", "SN-3", "SN-4")
    arms = np.array(fixture.R_nominal_mm) / 1e3
    assert np.allclose(arms[0], (0.133, 0.025, 0.036))
    assert np.allclose(np.hypot(arms[:, 1], arms[:, 2]), np.hypot(0.025, 0.036))
    assert np.allclose(arms[:, 1:].sum(axis=0), 0.0, atol=1e-12)


def test_round_trip(tiny, tmp_path):
    write_session(tmp_path, tiny.runs)
    doc = json.loads((tmp_path / "session.json").read_text())
    assert doc == {"format": "accel-triad-session/1", "modules": ["SN-1.csv", "SN-2.csv", "SN-3.csv"]}
    session = read_session(tmp_path)
    assert session.serials == ("SN-1", "SN-2", "SN-3")
    assert session.level_check == tiny.runs["SN-1"].meta.level_check
    assert np.allclose([m.meta.R_nominal_mm for m in session.modules],
                       [r.meta.R_nominal_mm for r in tiny.runs.values()])


@pytest.mark.parametrize("change, message", [
    (lambda d, doc: (d / "session.json").unlink(), "no session.json"),
    (lambda d, doc: doc.update(format="accel-triad-run/1"), "key 'format'"),
    (lambda d, doc: doc.update(modules=[]), "non-empty list"),
    (lambda d, doc: doc.update(modules=["SN-1.csv", "SN-1.csv"]), "'SN-1' is listed twice"),
    (lambda d, doc: doc.update(modules=["../SN-1.csv"]), "file name in the session folder"),
    (lambda d, doc: doc.update(modules=["SN-9.csv"]), "'SN-9.csv': no such file"),
    (lambda d, doc: (d / "SN-2.json").unlink(), "missing sidecar"),
    (lambda d, doc: _edit_sidecar(d / "SN-3.json", level_check={"delta_psi_minus_delta_lambda2_arcmin": 9.0}),
     "SN-3.csv: its level_check differs"),
])
def test_defects_are_one_line(tiny, tmp_path, change, message):
    write_session(tmp_path, tiny.runs)
    doc = json.loads((tmp_path / "session.json").read_text())
    change(tmp_path, doc)
    if (tmp_path / "session.json").exists():
        (tmp_path / "session.json").write_text(json.dumps(doc))
    with pytest.raises(RunFileError, match=message) as caught:   # SessionFileError, or a run's own defect
        read_session(tmp_path)
    assert "\n" not in str(caught.value)


def _edit_sidecar(path, **changes):
    doc = json.loads(path.read_text())
    doc.update(changes)
    path.write_text(json.dumps(doc))


def test_stand_result_round_trips_and_is_validated(tmp_path):
    stand = StandResult({"delta_psi_arcmin": 30.1, "delta_theta_c_arcmin": -19.9, "delta_lambda2_arcmin": None},
                        {"delta_psi_arcmin": 0.1, "delta_theta_c_arcmin": 0.12, "delta_lambda2_arcmin": None},
                        None, ("SN-1", "SN-2"), 100.0, 100000)
    stand.save(tmp_path / "stand.json")
    assert StandResult.load(tmp_path / "stand.json") == stand
    doc = stand.to_json()
    doc["sigma"]["delta_psi_arcmin"] = -1.0
    with pytest.raises(ResultFileError, match="a sigma is >= 0"):
        StandResult.from_json(doc)


def test_runs_with_other_readings_are_refused_naming_the_module(tiny):
    metas = [r.meta for r in tiny.runs.values()][:2]
    passes = [ModulePass("SN-1", None, None, "digest-a"), ModulePass("SN-2", None, None, "digest-b")]
    with pytest.raises(CalibrationInputError, match="SN-2: its t_s or angle columns differ from SN-1's"):
        combine(metas, passes, DynamicOptions())


def test_the_example_fixture_loads_and_round_trips(tmp_path):
    fixture = read_fixture(resource_dir("fixtures") / "example-8.json")
    assert len(fixture) == 8 and fixture.serials[0] == "ADXL-001"
    write_fixture(tmp_path / "f.json", fixture)
    assert read_fixture(tmp_path / "f.json") == fixture


@pytest.mark.parametrize("modules, message", [
    ([], "non-empty list"),
    ([{"serial": "a/b", "R_nominal_mm": [1, 2, 3]}], "module 1: 'serial' must be"),
    ([{"serial": "A", "R_nominal_mm": [1, 2, 3]}, {"serial": "A", "R_nominal_mm": [1, 2, 3]}], "listed twice"),
    ([{"serial": "A", "R_nominal_mm": [1, 2]}], "module A: 'R_nominal_mm' must be three finite numbers"),
])
def test_fixture_defects_are_one_line(tmp_path, modules, message):
    path = tmp_path / "fixture.json"
    path.write_text(json.dumps({"format": "triadcal-fixture/1", "modules": modules}))
    with pytest.raises(FixtureFileError, match=message):
        read_fixture(path)
