"""The history database: store calibration files, list a module's calibrations, drift."""
from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.results import unit_of

from .migrations import LATEST_VERSION, MIGRATIONS


class HistoryError(ValueError):
    """A history database that cannot be used; the message names the file."""


@dataclass(frozen=True)
class StoredCalibration:
    id: int
    serial: str
    date_utc: str
    method: str
    operator: str
    stand: str
    software_version: str
    duration_s: float
    samples: int
    run_file: str | None
    report_file: str | None
    values: dict[str, float | None]
    sigmas: dict[str, float | None]

    @property
    def date(self) -> datetime:
        return datetime.fromisoformat(self.date_utc).astimezone(UTC)


class HistoryStore:
    """One SQLite file; opening it brings its schema up to date."""

    def __init__(self, path):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(self.path)
        except (OSError, sqlite3.Error) as exc:
            raise HistoryError(f"{self.path}: cannot open the history database ({exc})") from None
        try:
            self._db.execute("PRAGMA foreign_keys = ON")
            self._migrate()
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise HistoryError(f"{self.path}: not a triadcal history database ({exc})") from None
        except HistoryError:
            self._db.close()
            raise

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> HistoryStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def schema_version(self) -> int:
        return self._db.execute("SELECT MAX(version) FROM schema_version").fetchone()[0] or 0

    def _migrate(self) -> None:
        with self._db:
            self._db.execute("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, "
                             "description TEXT NOT NULL, applied_utc TEXT NOT NULL)")
        current = self.schema_version()
        if current > LATEST_VERSION:
            raise HistoryError(f"{self.path}: schema version {current} is newer than this triadcal "
                               f"knows ({LATEST_VERSION}); update triadcal")
        for version, description, sql in MIGRATIONS:
            if version <= current:
                continue
            # SQLite's DDL is transactional: each migration lands whole or not at all.
            try:
                self._db.executescript("BEGIN;\n" + sql)
                self._db.execute("INSERT INTO schema_version VALUES (?, ?, ?)", (version, description, _now()))
                self._db.commit()
            except sqlite3.Error:
                self._db.rollback()
                raise

    def add(self, cal: CalibrationFile, *, report_file: str | None = None) -> int:
        """Store one calibration; returns its id."""
        r, res = cal.record, cal.result
        values, sigmas = res.flat(), res.flat_sigma()
        with self._db:
            self._db.execute("INSERT OR IGNORE INTO modules VALUES (?, ?)", (r.serial, r.date_utc))
            cursor = self._db.execute(
                "INSERT INTO calibrations (serial, date_utc, method, operator, stand, software_version, "
                "duration_s, samples, run_file, document, report_file) VALUES (?,?,?,?,?,?,?,?,?,?,?)",
                (r.serial, r.date_utc, res.method, r.operator, r.stand, r.software_version, res.duration_s,
                 res.samples, r.run_file, json.dumps(cal.to_json()), report_file))
            calibration_id = cursor.lastrowid
            self._db.executemany("INSERT INTO parameters VALUES (?, ?, ?, ?, ?)",
                                 [(calibration_id, name, value, sigmas.get(name), unit_of(name))
                                  for name, value in values.items()])
        return calibration_id

    def serials(self) -> list[str]:
        return [row[0] for row in self._db.execute("SELECT serial FROM modules ORDER BY serial")]

    def calibrations(self, serial: str, method: str | None = None) -> list[StoredCalibration]:
        """A module's calibrations, oldest first."""
        query = ("SELECT id, serial, date_utc, method, operator, stand, software_version, duration_s, samples, "
                 "run_file, report_file FROM calibrations WHERE serial = ?")
        args: tuple = (serial,)
        if method:
            query += " AND method = ?"
            args += (method,)
        rows = self._db.execute(query + " ORDER BY date_utc, id", args).fetchall()
        out = []
        for row in rows:
            params = self._db.execute("SELECT name, value, sigma FROM parameters WHERE calibration_id = ? "
                                      "ORDER BY rowid", (row[0],)).fetchall()
            out.append(StoredCalibration(*row, values={n: v for n, v, _ in params},
                                         sigmas={n: s for n, _, s in params}))
        return out

    def document(self, calibration_id: int) -> CalibrationFile:
        row = self._db.execute("SELECT document FROM calibrations WHERE id = ?", (calibration_id,)).fetchone()
        if row is None:
            raise HistoryError(f"{self.path}: no calibration with id {calibration_id}")
        return CalibrationFile.from_json(json.loads(row[0]), f"{self.path.name}: calibration {calibration_id}")


def _now() -> str:
    return datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
