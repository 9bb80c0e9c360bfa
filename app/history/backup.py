"""The backup triadcal keeps of a SQLite history: `history.sqlite.bak`, refreshed once a day.

Made with VACUUM INTO a temporary file that then replaces the old backup, so a backup is
always whole; never made from a database that fails SQLite's quick check, so a damaged
file does not overwrite the last good copy.
"""
from __future__ import annotations

import os
import sqlite3
import time
from pathlib import Path

from sqlalchemy.engine import Engine

BACKUP_AGE_S = 24 * 3600


def backup_path(db: Path) -> Path:
    return db.with_name(db.name + ".bak")


def refresh_backup(engine: Engine, db: Path) -> None:
    backup = backup_path(db)
    if backup.exists() and time.time() - backup.stat().st_mtime < BACKUP_AGE_S:
        return
    pooled = engine.raw_connection()  # VACUUM cannot run inside the transaction SQLAlchemy would begin
    try:
        sqlite = pooled.driver_connection
        assert sqlite is not None  # None only once the pool has invalidated the connection
        try:
            if sqlite.execute("PRAGMA quick_check").fetchone()[0] != "ok":
                return
        except sqlite3.DatabaseError:  # damaged beyond the check: the next query says so
            return
        partial = backup.with_name(f"{backup.name}.{os.getpid()}.tmp")
        partial.unlink(missing_ok=True)  # left by a run that died at this step
        sqlite.execute("VACUUM INTO ?", (str(partial),))
        with open(partial, "rb") as written:  # on disk before it replaces the last good copy
            os.fsync(written.fileno())
        os.replace(partial, backup)
    finally:
        pooled.close()
