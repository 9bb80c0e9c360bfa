"""Bring a history database to the newest schema, safely when several stations open it at once.

The version is read and every missing revision applied inside one transaction that first
takes a lock (PostgreSQL: an advisory transaction lock; SQLite: BEGIN EXCLUSIVE), so the
second of two first openers finds the schema made and does nothing. A database from
triadcal 0.2 (its own `schema_version` table) is stamped with the matching revision first.
"""
from __future__ import annotations

from importlib.resources import files

from sqlalchemy import inspect, text
from sqlalchemy.engine import Connection, Engine

from .engine import SQLITE_LOCK, is_read_only
from .errors import HistoryError, damaged
from .schema import TABLES

# The newest file in migrations/versions (a test checks): a database at it opens without
# loading Alembic, which is only imported when there is something to migrate.
HEAD_REVISION = "0004"
# triadcal 0.2's schema_version -> the revision that has the same tables.
LEGACY_REVISIONS = {1: "0001", 2: "0002"}
# Any constant: it names this application's migration lock among the server's advisory locks.
ADVISORY_LOCK_KEY = 0x7472696164


def _config(connection: Connection | None):
    from alembic.config import Config

    config = Config()
    config.set_main_option("script_location", str(files("triadcal.app.history") / "migrations"))
    config.attributes["connection"] = connection
    return config


def scripts_head() -> str | None:
    from alembic.script import ScriptDirectory

    return ScriptDirectory.from_config(_config(None)).get_current_head()


def current_revision(connection: Connection) -> str | None:
    if not inspect(connection).has_table("alembic_version"):
        return None
    return connection.execute(text("SELECT version_num FROM alembic_version")).scalar()


def migrate(engine: Engine, where, backup=None) -> None:
    """Upgrade to the head revision; `where` names the database in errors, `backup` is offered
    when the database turns out damaged."""
    with engine.connect() as connection:
        with connection.begin():
            revision = current_revision(connection)
            if revision == HEAD_REVISION:  # the usual case: no lock needed
                _check_tables(connection, where, backup)
                return
    if is_read_only(engine):
        if (revision or "") > HEAD_REVISION:
            raise _newer(where, revision)
        raise HistoryError(f"{where}: read-only here and at schema revision {revision!r}, which this triadcal "
                           f"({HEAD_REVISION!r}) cannot read without upgrading it; open it once where it is "
                           f"writable, or read it with the triadcal that wrote it")
    from alembic import command
    from alembic.util import CommandError

    with engine.connect().execution_options(**{SQLITE_LOCK: "EXCLUSIVE"}) as connection:
        with connection.begin():
            if connection.dialect.name == "postgresql":
                connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": ADVISORY_LOCK_KEY})
            _stamp_legacy(connection, where)
            try:
                command.upgrade(_config(connection), "head")
            except CommandError:
                raise _newer(where, current_revision(connection)) from None
            _check_tables(connection, where, backup)


def _newer(where, revision: str | None) -> HistoryError:
    return HistoryError(f"{where}: made by a newer triadcal (schema revision {revision!r}, this one knows up to "
                        f"{HEAD_REVISION!r}); update triadcal")


def _stamp_legacy(connection: Connection, where) -> None:
    tables = set(inspect(connection).get_table_names())
    if "alembic_version" in tables or "schema_version" not in tables:
        return
    version = connection.execute(text("SELECT MAX(version) FROM schema_version")).scalar()
    if version not in LEGACY_REVISIONS:
        raise HistoryError(f"{where}: schema version {version} is newer than this triadcal knows; update triadcal")
    from alembic import command

    command.stamp(_config(connection), LEGACY_REVISIONS[version])


def _check_tables(connection: Connection, where, backup) -> None:
    missing = [t for t in TABLES if not inspect(connection).has_table(t)]
    if missing:
        raise damaged(where, f"no table {', '.join(missing)}", backup)
