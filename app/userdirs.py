"""The per-user folders: all under $TRIADCAL_HOME when it is set, else where the platform
keeps such things (platformdirs: %LOCALAPPDATA% on Windows, ~/Library on macOS, XDG on Linux)."""
from __future__ import annotations

import os
from pathlib import Path

import platformdirs

from triadcal.estimator.errors import InputError

APP = "triadcal"
HOME_ENV = "TRIADCAL_HOME"


class UserDirError(InputError):
    """$TRIADCAL_HOME names a place where no folder can be made."""


def _home() -> Path | None:
    """$TRIADCAL_HOME, checked before any folder is made under it: a file there (or above it) would
    fail later as a FileExistsError or NotADirectoryError in whichever module first writes."""
    value = os.environ.get(HOME_ENV)
    if not value:
        return None
    home = Path(value).expanduser()
    existing = next((p for p in (home, *home.parents) if p.exists()), None)
    if existing is not None and not existing.is_dir():
        where = "is a file" if existing == home else f"{existing} is a file"
        raise UserDirError(f"{HOME_ENV}={home}: {where}; point {HOME_ENV} at a folder, or unset it")
    return home


def data_dir() -> Path:
    return _home() or platformdirs.user_data_path(APP, appauthor=False)


def history_db_path() -> Path:
    return data_dir() / "history.sqlite"


def offline_queue_dir() -> Path:
    """Calibrations saved while the history's server was unreachable, one SQLite file per server."""
    return data_dir() / "offline-queue"


def recordings_dir() -> Path:
    home = _home()
    return home / "recordings" if home else platformdirs.user_documents_path() / APP / "recordings"


def sessions_dir() -> Path:
    """Where the wizard's Save step proposes to put a session's files."""
    home = _home()
    return home / "sessions" if home else platformdirs.user_documents_path() / APP / "sessions"


def logs_dir() -> Path:
    home = _home()
    return home / "logs" if home else platformdirs.user_log_path(APP, appauthor=False)


def gui_settings_path() -> Path:
    """The window's remembered state (QSettings in INI format): geometry, recent files, last folder."""
    home = _home()
    return (home or platformdirs.user_config_path(APP, appauthor=False)) / "gui.ini"
