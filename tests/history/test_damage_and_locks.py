"""A database another program locks, a damaged page, a dropped table: one line that says what to do."""
import os
import sqlite3
import time

import pytest
from sqlalchemy import create_engine, text

from triadcal.app.cli import main
from triadcal.app.history import HistoryError, HistoryStore, parse_target
from triadcal.app.history.backup import backup_path


def test_a_lock_held_by_another_program_is_waited_for_boundedly_then_named(tmp_path, module):
    path = tmp_path / "h.sqlite"
    HistoryStore(str(path)).close()
    other = sqlite3.connect(path, isolation_level=None)
    other.execute("BEGIN IMMEDIATE")  # another program in the middle of a write
    store = HistoryStore(str(path), lock_wait_s=0.6)
    started = time.monotonic()
    with pytest.raises(HistoryError, match="locked by another program for more than 1 s; close it or wait"):
        store.add(module.calibration(0))
    assert 0.5 < time.monotonic() - started < 5
    other.execute("ROLLBACK")
    assert store.add(module.calibration(0)).new and store.count() == 1  # the lock gone, the next try works
    store.close()
    other.close()


def _store_years(db: str, module, years: int) -> None:
    with HistoryStore(db) as store:
        for k in range(years):
            store.add(module.calibration(k))


def test_a_damaged_page_names_the_file_and_the_backup_that_restores_it(tmp_path, module, capsys):
    db = tmp_path / "h.sqlite"
    _store_years(str(db), module, 25)
    backup_path(db).unlink()  # made at the first open, before the records: make today's
    HistoryStore(str(db)).close()
    with sqlite3.connect(db) as raw:
        root = raw.execute("SELECT rootpage FROM sqlite_master WHERE name = 'parameters'").fetchone()[0]
        page_size = raw.execute("PRAGMA page_size").fetchone()[0]
        assert raw.execute("PRAGMA page_count").fetchone()[0] > root + 3  # an inner page of a table of several
    with open(db, "r+b") as stream:
        stream.seek((root - 1) * page_size + 8)
        stream.write(os.urandom(page_size - 8))
    assert main(["history", "SN-1", "--db", str(db)]) == 2
    err = capsys.readouterr().err
    assert f"{db}: the history database is damaged (database disk image is malformed)" in err
    assert f"restore the backup triadcal keeps ({backup_path(db)}" in err and err.count("\n") == 1
    os.replace(backup_path(db), db)  # what the line says to do
    assert main(["history", "SN-1", "--db", str(db)]) == 0
    assert "module SN-1: 25 calibration(s)" in capsys.readouterr().out


def test_a_damaged_file_does_not_overwrite_the_last_good_backup(tmp_path, module):
    db = tmp_path / "h.sqlite"
    _store_years(str(db), module, 25)
    good = backup_path(db).read_bytes()
    with sqlite3.connect(db) as raw:
        root = raw.execute("SELECT rootpage FROM sqlite_master WHERE name = 'parameters'").fetchone()[0]
    with open(db, "r+b") as stream:
        stream.seek((root - 1) * 4096 + 8)
        stream.write(os.urandom(4096 - 8))
    os.utime(backup_path(db), (0, 0))  # a day old: due for a refresh
    with pytest.raises(HistoryError, match="damaged"):
        with HistoryStore(str(db)) as store:
            store.calibrations("SN-1")
    assert backup_path(db).read_bytes() == good


def test_a_dropped_table_is_named_in_one_line(history_db, module, capsys):
    _store_years(history_db, module, 2)
    target = parse_target(history_db)
    engine = create_engine(target.url or f"sqlite:///{history_db}")
    with engine.begin() as connection:
        connection.execute(text("DROP TABLE parameters"))
    engine.dispose()
    assert main(["history", "SN-1", "--db", history_db]) == 2
    err = capsys.readouterr().err
    assert "the history database is damaged (no table parameters)" in err and err.count("\n") == 1
    assert ("restore the backup triadcal keeps" if not target.is_server else "from the server's backup") in err
