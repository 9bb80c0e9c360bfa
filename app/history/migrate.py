"""Bring a history database to the newest schema, safely when several stations open it at once.

The version is read and every missing revision applied inside one transaction that first
takes a lock (PostgreSQL: an advisory transaction lock; SQLite: BEGIN EXCLUSIVE), so the
second of two first openers finds the schema made and does nothing. A database from
triadcal 0.2 (its own `schema_version` table) is stamped with the matching revision first.
"""
from __future__ import annotations

from importlib.resources import files

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from alembic.util import CommandError
from sqlalchemy import inspect, text
from sqlalchemy.engine import Connection, Engine

from .engine import SQLITE_LOCK
from .errors import HistoryError, damaged
from .schema import TABLES

# triadcal 0.2's schema_version -> the revision that has the same tables.
LEGACY_REVISIONS = {1: "0001", 2: "0002"}
# Any constant: it names this application's migration lock among the server's advisory locks.
ADVISORY_LOCK_KEY = 0x7472696164


def _config(connection: Connection) -> Config:
    config = Config()
    config.set_main_option("script_location", str(files("triadcal.app.history") / "migrations"))
    config.attributes["connection"] = connection
    return config


def head_revision() -> str:
    return ScriptDirectory.from_config(_config(None)).get_current_head()


def current_revision(connection: Connection) -> str | None:
    return MigrationContext.configure(connection).get_current_revision()


def migrate(engine: Engine, where, backup=None) -> None:
    """Upgrade to the head revision; `where` names the database in errors, `backup` is offered
    when the database turns out damaged."""
    head = head_revision()
    with engine.connect() as connection:
        with connection.begin():
            if current_revision(connection) == head:  # the usual case: no lock needed
                _check_tables(connection, where, backup)
                return
    with engine.connect().execution_options(**{SQLITE_LOCK: "EXCLUSIVE"}) as connection:
        with connection.begin():
            if connection.dialect.name == "postgresql":
                connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": ADVISORY_LOCK_KEY})
            _stamp_legacy(connection, where)
            try:
                command.upgrade(_config(connection), "head")
            except CommandError as exc:
                raise HistoryError(f"{where}: made by a newer triadcal (schema revision "
                                   f"{current_revision(connection)!r}, this one knows up to {head!r}); "
                                   f"update triadcal") from None
            _check_tables(connection, where, backup)


def _stamp_legacy(connection: Connection, where) -> None:
    tables = set(inspect(connection).get_table_names())
    if "alembic_version" in tables or "schema_version" not in tables:
        return
    version = connection.execute(text("SELECT MAX(version) FROM schema_version")).scalar()
    if version not in LEGACY_REVISIONS:
        raise HistoryError(f"{where}: schema version {version} is newer than this triadcal knows; update triadcal")
    command.stamp(_config(connection), LEGACY_REVISIONS[version])


def _check_tables(connection: Connection, where, backup) -> None:
    missing = [t for t in TABLES if not inspect(connection).has_table(t)]
    if missing:
        raise damaged(where, f"no table {', '.join(missing)}", backup)
