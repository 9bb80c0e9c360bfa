"""The per-user folders: all under $TRIADCAL_HOME when it is set, else where the platform
keeps such things (platformdirs: %LOCALAPPDATA% on Windows, ~/Library on macOS, XDG on Linux)."""
from __future__ import annotations

import os
from pathlib import Path

import platformdirs

APP = "triadcal"


def _home() -> Path | None:
    home = os.environ.get("TRIADCAL_HOME")
    return Path(home).expanduser() if home else None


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
