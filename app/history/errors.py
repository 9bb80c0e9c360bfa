"""The history's errors, and the database driver's errors said in one line that names the database."""
from __future__ import annotations

from sqlalchemy.exc import SQLAlchemyError

from triadcal.estimator.errors import InputError

# SQLSTATE classes of a lost or refused connection: 08 connection exception, 57P operator
# intervention (the server shutting down). A connection that never came up has no SQLSTATE.
_UNREACHABLE_SQLSTATES = ("08", "57P")
_UNDEFINED_TABLE = "42P01"
_INSUFFICIENT_RESOURCES = "53"  # 53100 disk full, 53200 out of memory, ...
# SQLite's own words for a write the disk refused (SQLITE_FULL, SQLITE_IOERR).
_DISK_REFUSED = ("database or disk is full", "disk i/o error")


class HistoryError(InputError):
    """A history database that cannot be used; the message names the database and what to do."""


class ServerUnreachable(HistoryError):
    """The PostgreSQL server did not answer: saving falls back to the offline queue."""


class DamagedHistory(HistoryError):
    """A database that is not (or no longer) a whole history; `where` names it, `reason` is the driver's words."""

    def __init__(self, message: str, where, reason: str):
        super().__init__(message)
        self.where, self.reason = where, reason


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
        return DamagedHistory(f"{where}: not a triadcal history database ({reason})", where, reason)
    if any(words in lowered for words in _DISK_REFUSED):
        return disk_refused(where, reason)
    if "malformed" in lowered or "no such table" in lowered or "no such column" in lowered:
        return damaged(where, reason, backup)
    orig = getattr(exc, "orig", None)
    if orig is not None and type(orig).__module__.startswith("psycopg"):
        if orig.sqlstate is None or orig.sqlstate.startswith(_UNREACHABLE_SQLSTATES):
            return ServerUnreachable(f"{where}: the server is unreachable ({reason})")
        if orig.sqlstate == _UNDEFINED_TABLE:
            return damaged(where, reason, backup)
        if orig.sqlstate.startswith(_INSUFFICIENT_RESOURCES):
            return HistoryError(f"{where}: the server is out of room ({reason}); nothing of this save was "
                                f"stored: ask its administrator to free space, then retry")
        if "row-level security" in lowered:
            return HistoryError(f"{where}: {reason}: this database role stores only its own station's "
                                f"calibrations (the owner maps roles to stations in station_roles)")
        return HistoryError(f"{where}: {reason}")
    return HistoryError(f"{where}: cannot use the history database ({reason})")


def disk_refused(where, reason: str) -> HistoryError:
    """A SQLite file whose disk is full or failing: SQLite rolled the transaction back."""
    folder = getattr(where, "path", None)
    room = f"free space in {folder.parent}" if folder is not None else "free space on its disk"
    return HistoryError(f"{where}: the disk refused the write ({reason}); nothing of this save was stored: "
                        f"{room} (or check the disk), then retry")


def damaged(where, reason: str, backup) -> DamagedHistory:
    if backup is None:
        remedy = "restore it from the server's backup"
    elif backup.exists():
        remedy = (f"restore the backup triadcal keeps ({backup}: copy it over the damaged file) "
                  f"or move the file away to start a new one")
    else:
        remedy = "move the file away to start a new one (there is no backup yet)"
    return DamagedHistory(f"{where}: the history database is damaged ({reason}); {remedy}", where, reason)
