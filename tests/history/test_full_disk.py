"""A full disk: the backup refresh cannot stop a save (the calibration is stored, one warning, the last
backup kept, no partial file); a history write the disk refuses is one line naming the file and what
to free, and nothing of it is stored."""
import errno
import os
import sqlite3

import pytest
from sqlalchemy.exc import OperationalError

from triadcal.app.cli import main
from triadcal.app.history import HistoryError, HistoryStore
from triadcal.app.history.backup import backup_path
from triadcal.app.history.errors import translate


def test_a_full_disk_at_the_backup_refresh_stores_the_calibration_with_one_warning(tmp_path, module, monkeypatch,
                                                                                 capsys):
    db = tmp_path / "history.sqlite"
    with HistoryStore(str(db)) as store:
        store.add(module.calibration(0))
    old_backup = backup_path(db).read_bytes()
    os.utime(backup_path(db), (0, 0))  # a day old: the next open refreshes it
    cal = module.calibration(1).save(tmp_path / "cal.json")

    # A real full file system needs root to mount; the disk is made full where the backup's bytes go
    # to disk (the fsync of its temporary copy), by a monkeypatch of that one call.
    def full_disk(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full_disk)
    assert main(["history", "--add", str(cal), "--db", str(db)]) == 0
    monkeypatch.undo()
    out, err = capsys.readouterr()
    assert "stored calibration 2 of module SN-1" in out
    assert err.count("\n") == 1 and err.startswith(f"warning: {backup_path(db)}: backup not refreshed "
                                                   f"(No space left on device); the last one, of 1970-01-01, is kept")
    assert f"Free about 1 MB in {tmp_path} for the next one" in err
    assert backup_path(db).read_bytes() == old_backup
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cal.json", "history.sqlite", "history.sqlite.bak"]
    with HistoryStore(str(db)) as store:
        assert store.count() == 2


def test_a_history_write_the_disk_refuses_names_the_file_and_what_to_free(tmp_path, module):
    db = tmp_path / "history.sqlite"
    with HistoryStore(str(db)) as store:
        store.add(module.calibration(0))
        # SQLite's own "database or disk is full" (SQLITE_FULL), for real: the file may not grow.
        pages = store._connection.exec_driver_sql("PRAGMA page_count").scalar()
        store._connection.exec_driver_sql(f"PRAGMA max_page_count = {pages}")
        store._connection.commit()
        with pytest.raises(HistoryError) as refused:
            for k in range(1, 20):  # until the pages it has are filled
                store.add(module.calibration(k))
        store._connection.exec_driver_sql("PRAGMA max_page_count = 1073741823")
        store._connection.commit()
        assert store.count() == k  # nothing of the refused save
        assert store.add(module.calibration(k)).new  # room again: the next try stores it
    message = str(refused.value)
    assert message == (f"{db}: the disk refused the write (database or disk is full); nothing of this save was "
                       f"stored: free space in {tmp_path} (or check the disk), then retry")


def test_sqlites_disk_io_error_is_said_the_same_way(tmp_path):
    db = tmp_path / "history.sqlite"
    from triadcal.app.history import parse_target

    driver = OperationalError("INSERT INTO calibrations ...", {}, sqlite3.OperationalError("disk I/O error"))
    message = str(translate(driver, parse_target(str(db)), locked_for_s=15))
    assert message == (f"{db}: the disk refused the write (disk I/O error); nothing of this save was stored: "
                       f"free space in {tmp_path} (or check the disk), then retry")
