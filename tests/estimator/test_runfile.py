"""Run files: round trip, and one clear message for every kind of damage."""
import json
import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from triadcal.estimator.model import LevelCheck
from triadcal.estimator.runfile import RunData, RunFileError, RunMeta, read_run, write_run


def _run(n=50, angles=True, level=True):
    t = np.arange(n) / 100.0
    rng = np.random.default_rng(0)
    meta = RunMeta(level_check=LevelCheck(0.25, 0.5) if level else None, extra={"operator": "A. N."})
    return RunData(t, rng.normal(0, 1, (n, 2)) if angles else None, 1500 + rng.normal(0, 100, (n, 3)), meta)


@pytest.fixture
def good(tmp_path):
    path = tmp_path / "run.csv"
    write_run(path, _run())
    return path


def test_round_trip_keeps_data_metadata_and_unknown_keys(good):
    back = read_run(good)
    original = _run()
    np.testing.assert_allclose(back.t, original.t)
    np.testing.assert_allclose(back.angles_rad, original.angles_rad, atol=1e-10)
    np.testing.assert_allclose(back.outputs, original.outputs, atol=1e-6)
    assert back.meta == original.meta
    assert json.loads(good.with_suffix(".json").read_text())["format"] == "accel-triad-run/1"


def test_free_hand_data_has_empty_angle_columns(tmp_path):
    path = tmp_path / "free.csv"
    write_run(path, _run(angles=False, level=False))
    assert path.read_text().splitlines()[1].count(",,,") == 1
    back = read_run(path)
    assert back.angles_rad is None and back.meta.level_check is None
    assert back.outputs.shape == (50, 3)


def test_sidecar_other_keys_are_ignored_and_output_unit_is_read(good):
    sidecar = good.with_suffix(".json")
    doc = json.loads(sidecar.read_text())
    doc.update({"output_unit": "counts", "vendor_thing": [1, 2]})
    sidecar.write_text(json.dumps(doc))
    meta = read_run(good).meta
    assert meta.output_unit == "counts" and meta.extra["vendor_thing"] == [1, 2]


def _replace_line(path, index, line):
    lines = path.read_text().splitlines()
    lines[index] = line
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("damage, message", [
    (lambda p: _replace_line(p, 0, "t_s,lambda1_deg,lambda2_deg,wx_mV,wy_mV"),
     r"run\.csv: row 1 \(header\): missing column\(s\) wz_mV"),
    (lambda p: _replace_line(p, 5, "0.04,1,2,3,abc,5"), r"run\.csv: row 6, column wy_mV: not a number: 'abc'"),
    (lambda p: _replace_line(p, 5, "0.01,1,2,3,4,5"), r"run\.csv: row 6, column t_s: time not strictly increasing"),
    (lambda p: _replace_line(p, 7, "0.06,1,2,nan,4,5"), r"run\.csv: row 8, column wx_mV: nan is not a finite number"),
    (lambda p: _replace_line(p, 3, "0.02,1,2,3,4"), r"run\.csv: row 4: 5 cells, the header has 6"),
    (lambda p: _replace_line(p, 3, "0.02,,2,3,4,5"), r"run\.csv: row 4: one lambda column is empty"),
    (lambda p: p.write_text(""), r"run\.csv: empty file"),
    (lambda p: p.write_text("t_s,lambda1_deg,lambda2_deg,wx_mV,wy_mV,wz_mV\n"), r"run\.csv: no data rows"),
    (lambda p: p.write_bytes(b"\xff\xfe\x00garbage"), r"run\.csv: not a text file"),
])
def test_bad_csv_gets_one_clear_message(good, damage, message):
    damage(good)
    with pytest.raises(RunFileError, match=message):
        read_run(good)


def _edit_sidecar(path, change):
    sidecar = path.with_suffix(".json")
    doc = json.loads(sidecar.read_text())
    change(doc)
    sidecar.write_text(json.dumps(doc))


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(format="accel-triad-run/9"), r"run\.json: key 'format' is 'accel-triad-run/9'"),
    (lambda d: d.pop("K_nominal_mV_per_g"), r"run\.json: missing key 'K_nominal_mV_per_g'"),
    (lambda d: d.update(R_nominal_mm=[1, 2]), r"run\.json: key 'R_nominal_mm' must be a list of three"),
    (lambda d: d.update(g_mps2="9.8"), r"run\.json: key 'g_mps2' must be a positive number"),
    (lambda d: d.update(output_unit="volts"), r"run\.json: key 'output_unit' is 'volts'"),
    (lambda d: d.update(level_check={"sigma_arcmin": 1}), r"run\.json: key 'level_check' must hold"),
])
def test_bad_sidecar_gets_one_clear_message(good, change, message):
    _edit_sidecar(good, change)
    with pytest.raises(RunFileError, match=message):
        read_run(good)


def test_missing_sidecar_and_missing_file(good):
    good.with_suffix(".json").unlink()
    with pytest.raises(RunFileError, match=r"run\.json: missing sidecar"):
        read_run(good)
    with pytest.raises(RunFileError, match="no such file"):
        write_run(good, _run())
        read_run(good.with_name("other.csv"))


def test_sidecar_that_is_not_json(good):
    good.with_suffix(".json").write_text("{not json")
    with pytest.raises(RunFileError, match=r"run\.json: not valid JSON"):
        read_run(good)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_damage_ends_in_a_clear_message_or_a_correct_read(tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("damage")
    path = folder / "run.csv"
    write_run(path, _run(n=20))
    target = data.draw(st.sampled_from([path, path.with_suffix(".json")]))
    raw = bytearray(target.read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        action = data.draw(st.sampled_from(["flip", "delete", "insert"]))
        at = data.draw(st.integers(0, len(raw) - 1)) if raw else 0
        if action == "flip" and raw:
            raw[at] = data.draw(st.integers(0, 255))
        elif action == "delete" and raw:
            del raw[at:at + data.draw(st.integers(1, 30))]
        else:
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=8))
    target.write_bytes(bytes(raw))
    try:
        run = read_run(path)
    except RunFileError as exc:
        message = str(exc)
        assert message.startswith(("run.csv", "run.json", str(folder))), message
        assert "\n" not in message
        return
    # A read that succeeds must be a consistent run.
    assert run.outputs.shape == (run.samples, 3) and np.isfinite(run.outputs).all()
    assert (np.diff(run.t) > 0).all()
    assert run.angles_rad is None or np.isfinite(run.angles_rad).all()
    shutil.rmtree(folder)
