"""The history's errors, and the database driver's errors said in one line that names the database."""
from __future__ import annotations

from sqlalchemy.exc import SQLAlchemyError

from triadcal.estimator.errors import InputError

# SQLSTATE classes of a lost or refused connection: 08 connection exception, 57P operator
# intervention (the server shutting down). A connection that never came up has no SQLSTATE.
_UNREACHABLE_SQLSTATES = ("08", "57P")
_UNDEFINED_TABLE = "42P01"


class HistoryError(InputError):
    """A history database that cannot be used; the message names the database and what to do."""


class ServerUnreachable(HistoryError):
    """The PostgreSQL server did not answer: saving falls back to the offline queue."""


def first_line(exc: BaseException) -> str:
    return (str(getattr(exc, "orig", None) or exc).strip().splitlines() or [type(exc).__name__])[0]


def translate(exc: SQLAlchemyError, where, *, locked_for_s: float, backup=None) -> HistoryError:
    """One line for a driver error: locked, damaged, unreachable, or the server's own words.

    `where` is the database as the user named it (never with a password), `backup` the
    SQLite backup to offer when the file is damaged.
    """
    reason = first_line(exc)
    lowered = reason.lower()
    if "database is locked" in lowered:
        return HistoryError(f"{where}: locked by another program for more than {locked_for_s:.0f} s; "
                            f"close it or wait, then retry")
    if "file is not a database" in lowered:
        return HistoryError(f"{where}: not a triadcal history database ({reason})")
    if "malformed" in lowered or "no such table" in lowered or "no such column" in lowered:
        return damaged(where, reason, backup)
    orig = getattr(exc, "orig", None)
    if orig is not None and type(orig).__module__.startswith("psycopg"):
        if orig.sqlstate is None or orig.sqlstate.startswith(_UNREACHABLE_SQLSTATES):
            return ServerUnreachable(f"{where}: the server is unreachable ({reason})")
        if orig.sqlstate == _UNDEFINED_TABLE:
            return damaged(where, reason, backup)
        return HistoryError(f"{where}: {reason}")
    return HistoryError(f"{where}: cannot use the history database ({reason})")


def damaged(where, reason: str, backup) -> HistoryError:
    if backup is None:
        remedy = "restore it from the server's backup"
    elif backup.exists():
        remedy = (f"restore the backup triadcal keeps ({backup}: copy it over the damaged file) "
                  f"or move the file away to start a new one")
    else:
        remedy = "move the file away to start a new one (there is no backup yet)"
    return HistoryError(f"{where}: the history database is damaged ({reason}); {remedy}")
