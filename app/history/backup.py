"""The backup triadcal keeps of a SQLite history: `history.sqlite.bak`, refreshed once a day.

Made with VACUUM INTO a temporary file that then replaces the old backup, so a backup is
always whole; never made from a database that fails SQLite's quick check, so a damaged
file does not overwrite the last good copy. A backup that cannot be written (a full disk)
leaves the last one as it was and is said in one line: the history itself stays usable.
"""
from __future__ import annotations

import os
import sqlite3
import time
from collections.abc import Callable
from pathlib import Path

from sqlalchemy.engine import Engine

BACKUP_AGE_S = 24 * 3600
MB = 1 << 20


def backup_path(db: Path) -> Path:
    return db.with_name(db.name + ".bak")


def refresh_backup(engine: Engine, db: Path, warn: Callable[[str], None]) -> None:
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
        try:
            partial.unlink(missing_ok=True)  # left by a run that died at this step
            write_copy(sqlite, partial)
            os.replace(partial, backup)
        except (OSError, sqlite3.Error) as exc:
            partial.unlink(missing_ok=True)
            warn(_not_refreshed(db, backup, exc))
    finally:
        pooled.close()


def write_copy(sqlite: sqlite3.Connection, partial: Path) -> None:
    """The database, compacted, at `partial`, on disk before it may replace the last good copy."""
    sqlite.execute("VACUUM INTO ?", (str(partial),))
    with open(partial, "rb") as written:
        os.fsync(written.fileno())


def _not_refreshed(db: Path, backup: Path, exc: BaseException) -> str:
    reason = getattr(exc, "strerror", None) or str(exc)
    kept = (f"the last one, of {time.strftime('%Y-%m-%d', time.gmtime(backup.stat().st_mtime))}, is kept"
            if backup.exists() else "there is none yet")
    return (f"warning: {backup}: backup not refreshed ({reason}); {kept}. Free about "
            f"{max(1, round(db.stat().st_size / MB))} MB in {db.parent} for the next one")
