"""Where the history lives: a SQLite file (the default) or a PostgreSQL server (a URL).

`--db` and TRIADCAL_DB take either. A URL is recognised before anything treats the text as
a path, so `--db postgresql://...` never becomes a folder named `postgresql:`.
"""
from __future__ import annotations

import hashlib
import os
import re
import socket
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.engine import URL, make_url
from sqlalchemy.exc import ArgumentError

from triadcal.app.userdirs import history_db_path

from .errors import HistoryError

# A scheme of two letters or more followed by a colon: "C:\..." stays a Windows path.
_LOOKS_LIKE_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]+:")
POSTGRES_SCHEMES = ("postgresql", "postgres", "postgresql+psycopg")


@dataclass(frozen=True)
class Target:
    """A SQLite file (`path`) or a PostgreSQL database (`url`); exactly one is set."""

    path: Path | None = None
    url: URL | None = None

    @property
    def is_server(self) -> bool:
        return self.url is not None

    def __str__(self) -> str:
        # As the user wrote it (without the driver's name), and never with a password.
        if self.url is None:
            return str(self.path)
        return self.url.set(drivername="postgresql").render_as_string(hide_password=True)

    def key(self) -> str:
        """A short name of this database that holds no credentials (names its offline queue)."""
        return hashlib.sha256(str(self).encode()).hexdigest()[:12]


def as_target(given: Target | str | os.PathLike | None) -> Target:
    return given if isinstance(given, Target) else parse_target(given)


def parse_target(text: str | os.PathLike | None) -> Target:
    """`--db`'s value; None means TRIADCAL_DB, else the per-user SQLite file."""
    if text is None:
        text = os.environ.get("TRIADCAL_DB") or None
        if text is None:
            path = history_db_path()
            path.parent.mkdir(parents=True, exist_ok=True)  # the app's own folder: made on first use
            return Target(path=path)
    text = os.fspath(text)
    if _LOOKS_LIKE_URL.match(text):
        return Target(url=_server_url(text))
    path = Path(text).expanduser()
    if not path.parent.is_dir():
        raise HistoryError(f"{path}: the folder {path.parent} does not exist (a typo? the history database "
                           f"is created only inside an existing folder)")
    return Target(path=path)


def _server_url(text: str) -> URL:
    try:
        url = make_url(text)
    except ArgumentError:
        raise HistoryError(f"{text.split('@')[-1]}: not a database URL (expected postgresql://USER@HOST/DATABASE)") \
            from None
    if url.drivername not in POSTGRES_SCHEMES:
        raise HistoryError(f"{url.drivername}://: unsupported database; give a SQLite file path or a "
                           f"postgresql://USER@HOST/DATABASE URL")
    if not url.database:
        raise HistoryError(f"{url.render_as_string(hide_password=True)}: the URL names no database "
                           f"(postgresql://USER@HOST/DATABASE)")
    return url.set(drivername="postgresql+psycopg")


def station_name(given: str | None = None) -> str:
    """The station a record names: given, else TRIADCAL_STATION, else this computer's host name."""
    return given or os.environ.get("TRIADCAL_STATION") or socket.gethostname()
