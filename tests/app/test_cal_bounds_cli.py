"""`apply` and `history --latest --format firmware` refuse an absurd calibration in one line naming
where it came from and the parameter, and note a file that carries no content hash."""
from __future__ import annotations

import json
import sqlite3

import numpy as np

from triadcal.app.cli import main
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.model import ARCMIN, TriadParams, sensor_output
from triadcal.estimator.results import CalibrationResult, parameter_set_from_model
from triadcal.estimator.runfile import RunData, RunMeta, write_run

TRIAD = TriadParams(K=[171.5, 175.8, 174.7], W0=[1504.2, 1500.2, 1495.5], alpha_x=15 * ARCMIN)


def calibration(serial="SN-7"):
    result = CalibrationResult("static", parameter_set_from_model(TRIAD, with_nonlinearity=False), None, 100.0, 10)
    return CalibrationFile(result, CalibrationRecord(serial, "op", "SDA-15", "2026-06-01T12:00:00Z", "0.2.0"))


def files(tmp_path, edit=None):
    doc = calibration().to_json()
    if edit is not None:
        edit(doc)
    (tmp_path / "cal.json").write_text(json.dumps(doc))
    f = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] * 5)
    write_run(tmp_path / "run.csv", RunData(np.arange(10) / 100.0, np.zeros((10, 2)), sensor_output(f, TRIAD),
                                            RunMeta()))
    return [str(tmp_path / "cal.json"), str(tmp_path / "run.csv"), "-o", str(tmp_path / "out.csv")]


def test_apply_refuses_a_hand_edited_angle_in_one_line(tmp_path, capsys):
    argv = files(tmp_path, lambda d: d["misalignment_arcmin"].update(alpha_x=1e6))
    assert main(["apply", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert "cal.json: alpha_x = 1e+06 arcmin" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out.csv").exists()


def test_apply_refuses_an_edit_within_the_bounds_by_the_hash(tmp_path, capsys):
    assert main(["apply", *files(tmp_path, lambda d: d["K_mV_per_g"].__setitem__(0, 172.0))]) == 2
    err = capsys.readouterr().err.strip()
    assert "cal.json: key 'calibration.content_sha256' does not match" in err and len(err.splitlines()) == 1


def test_apply_corrects_with_a_file_written_before_hashes_and_says_so(tmp_path, capsys):
    assert main(["apply", *files(tmp_path, lambda d: d["calibration"].pop("content_sha256"))]) == 0
    out, err = capsys.readouterr()
    assert err.strip().splitlines() == [
        "note: cal.json carries no content hash (written before triadcal checked them): its values are within "
        "a MEMS triad's bounds, but edits since it was written cannot be told"]
    assert "wrote" in out
    f = np.loadtxt(tmp_path / "out.csv", delimiter=",", skiprows=1)[:, 1:]
    np.testing.assert_allclose(np.linalg.norm(f, axis=1), 1.0, atol=1e-9)


def _stored(tmp_path, edit):
    """A history with one calibration whose stored document `edit` changed, its columns and parameter
    rows changed to agree (as a forger with write access to the file would)."""
    from triadcal.app.history import HistoryStore
    from triadcal.app.history.fingerprint import document_sha256

    db = tmp_path / "history.sqlite"
    with HistoryStore(str(db), station="bench") as store:
        store.add(calibration())
    with sqlite3.connect(db) as con:
        doc = json.loads(con.execute("SELECT document FROM calibrations").fetchone()[0])
        edit(doc)
        con.execute("UPDATE calibrations SET document = ?, content_sha256 = ?",
                    (json.dumps(doc), document_sha256(doc)))
        for name, value in (("alpha_x", doc["misalignment_arcmin"]["alpha_x"]),):
            con.execute("UPDATE parameters SET value = ? WHERE name = ?", (value, name))
    return str(db)


def test_history_latest_firmware_refuses_an_absurd_record(tmp_path, capsys):
    def absurd(doc):
        doc["misalignment_arcmin"]["alpha_x"] = 1e6
        doc["calibration"].pop("content_sha256")

    db = _stored(tmp_path, absurd)
    assert main(["history", "SN-7", "--db", db, "--latest", "--format", "firmware"]) == 2
    out, err = capsys.readouterr()
    assert "alpha_x = 1e+06 arcmin" in err and len(err.strip().splitlines()) == 1 and out == ""


def test_history_latest_notes_a_record_without_a_content_hash(tmp_path, capsys):
    db = _stored(tmp_path, lambda doc: doc["calibration"].pop("content_sha256"))
    assert main(["history", "SN-7", "--db", db, "--latest", "--format", "firmware"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["serial"] == "SN-7"
    assert err.startswith("note: ") and "calibration 1 carries no content hash" in err
    assert len(err.strip().splitlines()) == 1
