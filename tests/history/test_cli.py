"""`triadcal history` on both backends: list, drift, --latest for a flashing station, --copy-to,
and one line for every bad input."""
import errno
import json
import os
import shutil
import sqlite3
from pathlib import Path

import pytest

from triadcal.app.cli import main
from triadcal.app.history import HistoryStore

LEGACY = Path(__file__).with_name("data") / "history-0.2.sqlite"


def test_the_command_adds_lists_and_plots(history_db, module, tmp_path, capsys):
    paths = [module.calibration(k).save(tmp_path / f"cal{k}.json") for k in range(3)]
    assert main(["history", "--db", history_db, "--station", "stand-2", "--add", *map(str, paths)]) == 0
    assert capsys.readouterr().out.count("stored calibration") == 3
    assert main(["history", "--db", history_db, "--add", str(paths[0])]) == 0
    assert "already stored: calibration" in capsys.readouterr().out
    assert main(["history", "SN-1", "--db", history_db, "--param", "W0_x", "K_y",
                 "--plot", str(tmp_path / "drift.png")]) == 0
    out = capsys.readouterr().out
    assert "module SN-1: 3 calibration(s)" in out and out.count("stand-2") == 3
    w0_row = next(line for line in out.splitlines() if line.startswith("W0_x"))
    assert f"{2 * module.W0_STEP_MV:+.3f}" in w0_row and "+4.9" in w0_row  # 0.7 mV = 4.9 sigma
    assert (tmp_path / "drift.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_default_database_is_triadcal_db_else_the_users_file(history_db, module, tmp_path, monkeypatch, capsys):
    path = module.calibration(0).save(tmp_path / "cal.json")
    assert main(["history", "--add", str(path)]) == 0
    assert (tmp_path / "home" / "history.sqlite").exists()
    monkeypatch.setenv("TRIADCAL_DB", history_db)  # a path or a postgresql:// URL
    assert main(["history", "--add", str(path)]) == 0
    with HistoryStore(history_db) as store:
        assert store.count() == 1


def test_a_file_that_is_not_a_database_is_named(tmp_path, capsys):
    (tmp_path / "notes.sqlite").write_text("shopping list\n" * 100)
    assert main(["history", "--db", str(tmp_path / "notes.sqlite")]) == 2
    err = capsys.readouterr().err
    assert "notes.sqlite: not a triadcal history database" in err and err.count("\n") == 1


def test_the_latest_calibration_for_a_flashing_station(history_db, module, tmp_path, capsys):
    with HistoryStore(history_db, station="stand-1") as store:
        for k in (0, 2, 1):
            store.add(module.calibration(k))
    capsys.readouterr()
    assert main(["history", "--latest", "SN-1", "--format", "firmware", "--db", history_db]) == 0
    firmware = json.loads(capsys.readouterr().out)
    newest = module.calibration(2).to_json()["calibration"]
    assert firmware["date_utc"] == newest["date_utc"] and firmware["station"] == "stand-1"
    assert firmware["C"] == newest["firmware"]["C"] and firmware["b"] == newest["firmware"]["b"]
    assert firmware["output_unit"] == "mV"
    assert main(["history", "--latest", "SN-1", "--db", history_db]) == 0
    assert json.loads(capsys.readouterr().out) == module.calibration(2).to_json()
    assert main(["history", "--latest", "SN-9", "--format", "firmware", "--db", history_db]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "no calibrations of module 'SN-9'" in captured.err


@pytest.mark.parametrize("argv, message", [
    (["history", "NOPE"], "no calibrations of module 'NOPE'"),
    (["history", "SN-1", "--param", "K_q"], "--param: no values of K_q"),
    (["history", "--add", "missing.json"], "missing.json: no such file"),
    (["history", "--latest"], "--latest needs SERIAL"),
])
def test_the_command_names_what_is_wrong(history_db, module, capsys, argv, message):
    with HistoryStore(history_db) as store:
        store.add(module.calibration(0))
    assert main([*argv, "--db", history_db]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_calibration_file_dated_yesterday_is_refused_and_the_history_still_reads(history_db, module, tmp_path,
                                                                                    capsys):
    good = module.calibration(0).save(tmp_path / "good.json")
    doc = module.calibration(1).to_json()
    doc["calibration"]["date_utc"] = "yesterday"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert main(["history", "--db", history_db, "--add", str(good)]) == 0
    assert main(["history", "--db", history_db, "--add", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.json: key 'calibration.date_utc' is 'yesterday' is not an ISO 8601 UTC date" in err
    assert err.count("\n") == 1
    assert main(["history", "SN-1", "--db", history_db]) == 0
    assert "module SN-1: 1 calibration(s)" in capsys.readouterr().out


def test_a_bad_date_stored_by_triadcal_0_2_is_named_in_one_line(tmp_path, capsys):
    path = tmp_path / "history.sqlite"
    shutil.copy(LEGACY, path)
    with sqlite3.connect(path) as db:
        db.execute("UPDATE calibrations SET date_utc = 'yesterday' WHERE id = 2")
    assert main(["history", "SN-OLD", "--db", str(path)]) == 2
    err = capsys.readouterr().err
    assert "calibration 2 of SN-OLD: date_utc 'yesterday' is not an ISO 8601 UTC date" in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("db, message", [
    ("{tmp}/no-such-folder/h.sqlite", "no-such-folder does not exist"),
    ("{tmp}/plain-file/h.sqlite", "plain-file does not exist"),
    ("postgresql:/oops/typo", "not a database URL"),
    ("mysql://lab/history", "mysql://: unsupported database"),
    ("postgresql://nobody:s3cret@/history?host={tmp}/no-server", "the server is unreachable"),
])
def test_a_mistyped_db_is_one_line_and_creates_nothing(tmp_path, monkeypatch, capsys, db, message):
    (tmp_path / "plain-file").write_text("")
    monkeypatch.chdir(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    assert main(["history", "SN-1", "--db", db.format(tmp=tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "s3cret" not in err
    assert sorted(tmp_path.rglob("*")) == before  # no folder named postgresql:, no empty database


@pytest.mark.parametrize("argv", [[], ["SN-1"], ["--latest", "SN-1"], ["--sync"]])
def test_reading_a_db_file_that_does_not_exist_names_it_and_creates_nothing(tmp_path, capsys, argv):
    typo = tmp_path / "histroy.sqlite"
    assert main(["history", *argv, "--db", str(typo)]) == 2
    err = capsys.readouterr().err
    assert f"--db {typo}: no such history database" in err and err.count("\n") == 1
    assert not any(tmp_path.glob("histroy*"))  # no empty database, no backup of one


def test_copy_to_moves_a_sqlite_history_into_postgresql_without_loss(tmp_path, postgres_url, module, capsys):
    path = tmp_path / "history.sqlite"
    shutil.copy(LEGACY, path)
    with HistoryStore(str(path), station="stand-1") as store:
        store.add(module.calibration(5, serial="SN-NEW"), report_file="/lab/r.pdf", run_sha256="cd" * 32)
        source = store.records()
    assert main(["history", "--db", str(path), "--copy-to", postgres_url]) == 0
    out = capsys.readouterr().out
    assert "copied 5 calibration(s)" in out and "source 5, found in the target 5" in out
    with HistoryStore(postgres_url) as server:
        copied = server.records()
        assert server.serials() == ["SN-NEW", "SN-OLD", "SN-OTHER"]
    assert copied == source  # every column of every row, parameters and first-seen dates included
    assert main(["history", "--db", str(path), "--copy-to", postgres_url]) == 0  # again: nothing twice
    again = capsys.readouterr().out
    assert "copied 0 calibration(s)" in again and "(5 already there)" in again


def _stored(module, tmp_path):
    db = str(tmp_path / "history.sqlite")
    paths = [module.calibration(k).save(tmp_path / f"cal{k}.json") for k in range(2)]
    assert main(["history", "--db", db, "--add", *map(str, paths)]) == 0
    return db


def test_a_full_disk_leaves_the_old_drift_plot_and_no_partial_one(module, tmp_path, capsys, monkeypatch):
    db = _stored(module, tmp_path)
    plot = tmp_path / "plots" / "drift.png"
    plot.parent.mkdir()
    plot.write_bytes(b"last year's plot")
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left")))
    capsys.readouterr()
    assert main(["history", "SN-1", "--db", db, "--param", "W0_x", "--plot", str(plot)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"cannot write {plot}: no space left on the device" in err
    assert [p.name for p in plot.parent.iterdir()] == ["drift.png"] and plot.read_bytes() == b"last year's plot"


@pytest.mark.parametrize("plot, reason", [("drift.json", "not an image file name; use .png, .pdf, .svg"),
                                          ("/proc/drift.png", "cannot write in /proc")])
def test_a_plot_that_cannot_be_written_is_named_before_the_history_is_touched(module, tmp_path, capsys, plot, reason):
    path = module.calibration(0).save(tmp_path / "cal.json")
    db = tmp_path / "history.sqlite"
    assert main(["history", "SN-1", "--db", str(db), "--add", str(path), "--plot", plot]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and f"--plot {plot}: {reason}" in err
    assert not db.exists()
