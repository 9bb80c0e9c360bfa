"""The history database: store calibration files, list a module's calibrations, copy records.

One API over SQLite and PostgreSQL (SQLAlchemy Core). Opening brings the schema up to
date (migrate.py). A calibration file is stored once, however often it is added: its
content hash is unique. Every record read is checked against its calibration file
(records.verified), so one altered or forged outside triadcal is refused, never served.
"""
from __future__ import annotations

import itertools
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import delete, func, literal_column, select
from sqlalchemy.dialects.postgresql import insert as postgresql_insert
from sqlalchemy.dialects.sqlite import insert as sqlite_insert
from sqlalchemy.engine import Connection
from sqlalchemy.exc import SQLAlchemyError

from triadcal.estimator.calfile import CalibrationFile, parse_date_utc

from .backup import backup_path, refresh_backup
from .engine import SQLITE_LOCK, history_engine, is_read_only
from .errors import HistoryError, translate
from .migrate import current_revision, migrate
from .records import Record, record_of, verified
from .schema import calibrations, modules, parameters, station_roles
from .shown import shown
from .target import Target, as_target, station_name

# A transaction that meets another program's lock waits (SQLite's busy handler, a third of
# the store's lock_wait_s at a time), then is retried; once lock_wait_s have passed the user is told.
LOCK_ATTEMPTS = 3
RETRY_PAUSE_S = 0.05  # grows with each try: 0.05, 0.1, 0.15 s ...
LOCK_WAIT_S = 15.0
LISTED = ("id", "serial", "date_utc", "method", "operator", "stand", "software_version", "duration_s", "samples",
          "run_file", "report_file", "station", "run_sha256", "content_sha256")
Warn = Callable[[str], None]


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr)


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
    station: str | None
    run_sha256: str | None
    content_sha256: str | None
    values: dict[str, float | None]
    sigmas: dict[str, float | None]

    @property
    def date(self) -> datetime:
        return parse_date_utc(self.date_utc)


@dataclass(frozen=True)
class Stored:
    id: int
    new: bool  # False: the same calibration file was already there, under this id


class HistoryStore:
    """One history database (a SQLite file or a PostgreSQL URL); see target.parse_target.

    On a server whose station_roles maps the login role to a station, that station is the one
    stored, whatever `station` says: the server's row-level security accepts no other.
    `warn` hears what does not stop the work (a backup not refreshed).
    """

    def __init__(self, target: Target | str | None = None, *, station: str | None = None,
                 lock_wait_s: float = LOCK_WAIT_S, warn: Warn = _to_stderr):
        self.target = as_target(target)
        self.station = station_name(station)
        self._role_station: str | None = None
        self._warn = warn
        self._lock_wait_s = lock_wait_s
        self._backup = None if self.target.path is None else backup_path(self.target.path)
        self._engine = history_engine(self.target, busy_timeout_s=lock_wait_s / LOCK_ATTEMPTS)
        try:
            self._retrying(self._open)
        except HistoryError:
            self._engine.dispose()
            raise

    @property
    def read_only(self) -> bool:
        """A SQLite file this process cannot write: read, never written (not even its backup)."""
        return is_read_only(self._engine)

    def _open(self) -> None:
        migrate(self._engine, self.target, self._backup)
        if self.target.path is not None and not self.read_only:
            refresh_backup(self._engine, self.target.path, self._warn)
        self._connection = self._engine.connect()
        if self.target.is_server:
            with self._connection.begin():
                self._role_station = self._connection.execute(select(station_roles.c.station).where(
                    station_roles.c.role_name == literal_column("current_user"))).scalar()
            self.station = self._role_station or self.station

    def close(self) -> None:
        self._connection.close()
        self._engine.dispose()

    def __enter__(self) -> HistoryStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _retrying(self, step):
        """step(), retried while another program holds the lock, until lock_wait_s have really passed;
        driver errors become one-line HistoryErrors. SQLite answers BUSY at once, without its busy
        handler, where waiting could deadlock: a pause before the next try lets the other side finish."""
        deadline = time.monotonic() + self._lock_wait_s
        for attempt in itertools.count(1):
            try:
                return step()
            except SQLAlchemyError as exc:
                left = deadline - time.monotonic()
                if left <= 0 or "database is locked" not in str(exc):
                    raise translate(exc, self.target, locked_for_s=self._lock_wait_s, backup=self._backup) from None
                time.sleep(min(RETRY_PAUSE_S * attempt, left))

    def _run(self, work, *, writes: bool = False):
        """work(connection) in one transaction."""
        if writes and self.read_only:
            raise HistoryError(f"{self.target}: read-only here (the file or its folder is not writable); "
                               f"nothing stored: store into a writable history (--db)")

        def transaction():
            connection = self._connection.execution_options(**{SQLITE_LOCK: "IMMEDIATE" if writes else "DEFERRED"})
            with connection.begin():
                return work(connection)

        return self._retrying(transaction)

    def revision(self) -> str | None:
        return self._run(current_revision)

    def add(self, cal: CalibrationFile, *, report_file: str | None = None, run_sha256: str | None = None) -> Stored:
        """Store one calibration file, named by this store's station (once: see Stored.new)."""
        self._check_date(cal.record.date_utc, f"calibration file of {shown(cal.record.serial)}")
        return self.put(record_of(cal, station=self.station, report_file=report_file, run_sha256=run_sha256))

    def put(self, record: Record) -> Stored:
        """Store a record as another store's records() gave it; a content hash already here is not stored again.
        A station role's records are stored as its own station's (a queued one may name the host)."""
        if self._role_station is not None:
            record = Record(record.module, {**record.calibration, "station": self._role_station}, record.parameters)
        return self._run(lambda connection: _insert(connection, record), writes=True)

    def records(self) -> list[Record]:
        def work(connection: Connection) -> list[Record]:
            first_seen = dict(connection.execute(select(modules.c.serial, modules.c.first_seen_utc)).all())
            rows = connection.execute(select(calibrations).order_by(calibrations.c.id)).mappings().all()
            by_calibration = _parameters_of(connection, [row["id"] for row in rows])
            for row in rows:
                verified(self.target, row, by_calibration[row["id"]])
            return [Record({"serial": row["serial"], "first_seen_utc": first_seen[row["serial"]]},
                           {k: v for k, v in row.items() if k != "id"},
                           [{k: v for k, v in p.items() if k != "calibration_id"} for p in by_calibration[row["id"]]])
                    for row in rows]

        return self._run(work)

    def remove(self, content_hashes: list[str]) -> None:
        def work(connection: Connection) -> None:
            doomed = select(calibrations.c.id).where(calibrations.c.content_sha256.in_(content_hashes))
            connection.execute(delete(parameters).where(parameters.c.calibration_id.in_(doomed)))
            connection.execute(delete(calibrations).where(calibrations.c.content_sha256.in_(content_hashes)))

        self._run(work, writes=True)

    def count(self) -> int:
        return self._run(lambda connection: connection.execute(select(func.count()).select_from(calibrations))
                         .scalar_one())

    def count_of(self, content_hashes: list[str]) -> int:
        """How many of these calibration files are stored here."""
        return self._run(lambda connection: connection.execute(
            select(func.count()).where(calibrations.c.content_sha256.in_(content_hashes))).scalar_one())

    def serials(self) -> list[str]:
        return self._run(lambda connection: list(connection.execute(
            select(modules.c.serial).order_by(modules.c.serial)).scalars()))

    def calibrations(self, serial: str, method: str | None = None) -> list[StoredCalibration]:
        """A module's calibrations, oldest first."""
        query = select(*(calibrations.c[name] for name in LISTED), calibrations.c.document) \
            .where(calibrations.c.serial == serial)
        if method:
            query = query.where(calibrations.c.method == method)

        def work(connection: Connection) -> list[StoredCalibration]:
            rows = connection.execute(query.order_by(calibrations.c.date_utc, calibrations.c.id)).mappings().all()
            by_calibration = _parameters_of(connection, [row["id"] for row in rows])
            return [self._listed(row, by_calibration[row["id"]]) for row in rows]

        return self._run(work)

    def latest(self, serial: str) -> StoredCalibration | None:
        listed = self.calibrations(serial)
        return listed[-1] if listed else None

    def document(self, calibration_id: int) -> CalibrationFile:
        def work(connection: Connection) -> CalibrationFile:
            row = connection.execute(select(calibrations).where(calibrations.c.id == calibration_id)).mappings().first()
            if row is None:
                raise HistoryError(f"{self.target}: no calibration with id {calibration_id}")
            return verified(self.target, row, _parameters_of(connection, [calibration_id])[calibration_id])

        return self._run(work)

    def _listed(self, row, params: list[dict]) -> StoredCalibration:
        self._check_date(row["date_utc"], f"calibration {row['id']} of {shown(row['serial'])}")
        verified(self.target, row, params)
        return StoredCalibration(**{name: row[name] for name in LISTED}, values={p["name"]: p["value"] for p in params},
                                 sigmas={p["name"]: p["sigma"] for p in params})

    def _check_date(self, date_utc: str, what: str) -> None:
        try:
            parse_date_utc(date_utc)
        except ValueError as exc:
            raise HistoryError(f"{self.target}: {what}: date_utc {exc}; correct or remove it") from None


def _parameters_of(connection: Connection, calibration_ids: list[int]) -> dict[int, list[dict]]:
    out: dict[int, list[dict]] = {i: [] for i in calibration_ids}
    rows = connection.execute(select(parameters).where(parameters.c.calibration_id.in_(calibration_ids))
                              .order_by(parameters.c.calibration_id, parameters.c.position)).mappings()
    for row in rows:
        out[row["calibration_id"]].append(dict(row))
    return out


def _insert(connection: Connection, record: Record) -> Stored:
    insert = sqlite_insert if connection.dialect.name == "sqlite" else postgresql_insert
    connection.execute(insert(modules).values(record.module).on_conflict_do_nothing())
    digest = record.calibration["content_sha256"]
    new_id = connection.execute(insert(calibrations).values(record.calibration)
                                .on_conflict_do_nothing(index_elements=["content_sha256"])
                                .returning(calibrations.c.id)).scalar()
    if new_id is None:
        return Stored(connection.execute(select(calibrations.c.id).where(calibrations.c.content_sha256 == digest))
                      .scalar_one(), new=False)
    if record.parameters:
        connection.execute(parameters.insert(), [dict(p, calibration_id=new_id) for p in record.parameters])
    return Stored(new_id, new=True)
