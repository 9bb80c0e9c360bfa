"""Ordered schema migrations of the history database (docs/history.md).

Each entry is (version, description, SQL). A database records every version applied in
`schema_version`; opening it applies the missing ones in order, each in one transaction.
Never edit an entry once released: add the next one.
"""
from __future__ import annotations

MIGRATIONS: list[tuple[int, str, str]] = [
    (1, "modules, calibrations and their parameters", """
        CREATE TABLE modules (
            serial         TEXT PRIMARY KEY,
            first_seen_utc TEXT NOT NULL
        );
        CREATE TABLE calibrations (
            id               INTEGER PRIMARY KEY AUTOINCREMENT,
            serial           TEXT NOT NULL REFERENCES modules(serial),
            date_utc         TEXT NOT NULL,
            method           TEXT NOT NULL,
            operator         TEXT NOT NULL,
            stand            TEXT NOT NULL,
            software_version TEXT NOT NULL,
            duration_s       REAL NOT NULL,
            samples          INTEGER NOT NULL,
            run_file         TEXT,
            document         TEXT NOT NULL
        );
        CREATE TABLE parameters (
            calibration_id INTEGER NOT NULL REFERENCES calibrations(id) ON DELETE CASCADE,
            name           TEXT NOT NULL,
            value          REAL,
            sigma          REAL,
            unit           TEXT NOT NULL,
            PRIMARY KEY (calibration_id, name)
        );
    """),
    (2, "report file per calibration; index for a module's calibrations over time", """
        ALTER TABLE calibrations ADD COLUMN report_file TEXT;
        CREATE INDEX calibrations_by_module ON calibrations(serial, date_utc);
    """),
]

LATEST_VERSION = MIGRATIONS[-1][0]
