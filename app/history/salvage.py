"""A damaged SQLite history file moved aside, and the records it still holds read out of it.

The file, with its -wal (which may hold its last commits) and its backup, is renamed, never
copied or deleted, to a dated name beside it: nothing is lost, and a new file can take its
place without the old backup being refreshed from it. The
rows are then read one calibration at a time, so a damaged page loses only the rows on it;
a row is kept only when its calibration file parses and matches its hash and columns.
"""
from __future__ import annotations

import contextlib
import itertools
import json
import sqlite3
from datetime import UTC, datetime
from pathlib import Path

from .errors import HistoryError
from .records import Record, verified

_SIDE_FILES = ("-wal", "-shm", ".bak")


def move_aside(path: Path, now: datetime | None = None) -> Path:
    """Rename `path` to `<stem>.damaged-<UTC time>[-n]<suffix>` beside it; returns the new name."""
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")
    for n in itertools.count():
        aside = path.with_name(f"{path.stem}.damaged-{stamp}{f'-{n}' if n else ''}{path.suffix}")
        if not any(aside.with_name(aside.name + side).exists() for side in ("", *_SIDE_FILES)):
            break
    for side in _SIDE_FILES:
        with contextlib.suppress(FileNotFoundError):
            path.with_name(path.name + side).rename(aside.with_name(aside.name + side))
    path.rename(aside)
    return aside


def salvage(path: Path) -> tuple[list[Record], int]:
    """(the records of `path` that pass their checks, as they were stored; how many more could be found
    but not read or checked). A file that is no database at all holds none."""
    try:
        db = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        db.row_factory = sqlite3.Row
    except sqlite3.Error:
        return [], 0
    recovered: list[Record] = []
    lost = 0
    try:
        for calibration_id in range(1, _largest_id(db) + 1):
            try:
                row = db.execute("SELECT * FROM calibrations WHERE id = ?", (calibration_id,)).fetchone()
            except sqlite3.Error:  # on a damaged page
                lost += 1
                continue
            if row is None:
                continue
            record = _checked(db, path, dict(row))
            if record is None:
                lost += 1
            else:
                recovered.append(record)
    finally:
        db.close()
    return recovered, lost


def _largest_id(db: sqlite3.Connection) -> int:
    """The largest id ever given (sqlite_sequence, else the table's largest rowid); 0 when neither is readable."""
    for query in ("SELECT seq FROM sqlite_sequence WHERE name = 'calibrations'", "SELECT MAX(id) FROM calibrations"):
        with contextlib.suppress(sqlite3.Error):
            largest = db.execute(query).fetchone()
            if largest and largest[0]:
                return int(largest[0])
    return 0


def _checked(db: sqlite3.Connection, path: Path, row: dict) -> Record | None:
    try:
        row["document"] = json.loads(row["document"])
        parameters = [dict(p) for p in db.execute("SELECT * FROM parameters WHERE calibration_id = ?", (row["id"],))]
        verified(path, row, parameters)
        first_seen = db.execute("SELECT first_seen_utc FROM modules WHERE serial = ?", (row["serial"],)).fetchone()
    except (sqlite3.Error, TypeError, ValueError, KeyError, HistoryError):
        return None
    return Record({"serial": row["serial"], "first_seen_utc": first_seen[0] if first_seen else row["date_utc"]},
                  {k: v for k, v in row.items() if k != "id"},
                  [{k: v for k, v in p.items() if k != "calibration_id"} for p in parameters])
