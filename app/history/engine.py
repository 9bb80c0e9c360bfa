"""A SQLAlchemy engine for a history target, set up so that several stations can share it.

SQLite: WAL (readers never wait for the writer), a busy timeout and foreign keys on. A
transaction that writes begins IMMEDIATE (it takes the write lock first, so it never fails
half-way on upgrading a read lock), the migration EXCLUSIVE; reads begin DEFERRED.
A SQLite file this process cannot write (a read-only mount, a file of another user) is opened
read-only (`mode=ro`; also `immutable=1` when its folder cannot take SQLite's -shm file) and
nothing is written to it, not even the WAL set-up.
PostgreSQL: psycopg 3 with a connect timeout, so an unreachable server is reported in seconds.
"""
from __future__ import annotations

import os
from pathlib import Path

from sqlalchemy import create_engine, event
from sqlalchemy.engine import URL, Engine

from .target import Target

CONNECT_TIMEOUT_S = 5
SQLITE_LOCK = "sqlite_lock"  # execution option: how a transaction begins (DEFERRED, IMMEDIATE, EXCLUSIVE)


def read_only_options(path: Path) -> dict[str, str] | None:
    """SQLite's URI options for a file this process cannot write; None when it can (or it is yet to be made)."""
    folder_writable = os.access(path.parent, os.W_OK)
    if not path.exists() or (folder_writable and os.access(path, os.W_OK)):
        return None
    if folder_writable or path.with_name(path.name + "-wal").exists():  # a WAL to read: SQLite needs its -shm
        return {"mode": "ro"}
    return {"mode": "ro", "immutable": "1"}


def history_engine(target: Target, busy_timeout_s: float) -> Engine:
    """The engine of a target; `engine.url.query` has "mode" when a SQLite file is opened read-only."""
    if target.url is not None:  # a server
        return create_engine(target.url, connect_args={"connect_timeout": CONNECT_TIMEOUT_S})
    assert target.path is not None
    read_only = read_only_options(target.path)
    url = (URL.create("sqlite", database=str(target.path)) if read_only is None else
           URL.create("sqlite", database=target.path.resolve().as_uri(), query={**read_only, "uri": "true"}))
    engine = create_engine(url, connect_args={"timeout": busy_timeout_s})

    @event.listens_for(engine, "connect")
    def _configure(dbapi_connection, _record):
        dbapi_connection.isolation_level = None  # the driver leaves BEGIN to the "begin" hook below
        dbapi_connection.execute("PRAGMA foreign_keys = ON")
        if read_only is None and dbapi_connection.execute("PRAGMA journal_mode").fetchone()[0] != "wal":
            dbapi_connection.execute("PRAGMA journal_mode = WAL")

    @event.listens_for(engine, "begin")
    def _begin(connection):
        connection.exec_driver_sql(f"BEGIN {connection.get_execution_options().get(SQLITE_LOCK, 'DEFERRED')}")

    return engine


def is_read_only(engine: Engine) -> bool:
    return "mode" in engine.url.query
