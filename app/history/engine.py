"""A SQLAlchemy engine for a history target, set up so that several stations can share it.

SQLite: WAL (readers never wait for the writer), a busy timeout and foreign keys on. A
transaction that writes begins IMMEDIATE (it takes the write lock first, so it never fails
half-way on upgrading a read lock), the migration EXCLUSIVE; reads begin DEFERRED.
PostgreSQL: psycopg 3 with a connect timeout, so an unreachable server is reported in seconds.
"""
from __future__ import annotations

from sqlalchemy import create_engine, event
from sqlalchemy.engine import URL, Engine

from .target import Target

CONNECT_TIMEOUT_S = 5
SQLITE_LOCK = "sqlite_lock"  # execution option: how a transaction begins (DEFERRED, IMMEDIATE, EXCLUSIVE)


def history_engine(target: Target, busy_timeout_s: float) -> Engine:
    if target.url is not None:  # a server
        return create_engine(target.url, connect_args={"connect_timeout": CONNECT_TIMEOUT_S})
    engine = create_engine(URL.create("sqlite", database=str(target.path)),
                           connect_args={"timeout": busy_timeout_s})

    @event.listens_for(engine, "connect")
    def _configure(dbapi_connection, _record):
        dbapi_connection.isolation_level = None  # the driver leaves BEGIN to the "begin" hook below
        dbapi_connection.execute("PRAGMA foreign_keys = ON")
        if dbapi_connection.execute("PRAGMA journal_mode").fetchone()[0] != "wal":
            dbapi_connection.execute("PRAGMA journal_mode = WAL")

    @event.listens_for(engine, "begin")
    def _begin(connection):
        connection.exec_driver_sql(f"BEGIN {connection.get_execution_options().get(SQLITE_LOCK, 'DEFERRED')}")

    return engine
