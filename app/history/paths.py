"""Where the history database lives: $TRIADCAL_HOME, else the platform's user data folder."""
from __future__ import annotations

import os
import sys
from pathlib import Path

DB_NAME = "history.sqlite"


def user_data_dir() -> Path:
    if os.environ.get("TRIADCAL_HOME"):
        return Path(os.environ["TRIADCAL_HOME"]).expanduser()
    home = Path.home()
    if sys.platform == "win32":
        return Path(os.environ.get("LOCALAPPDATA", home / "AppData" / "Local")) / "triadcal"
    if sys.platform == "darwin":
        return home / "Library" / "Application Support" / "triadcal"
    return Path(os.environ.get("XDG_DATA_HOME") or home / ".local" / "share") / "triadcal"


def default_db_path() -> Path:
    return user_data_dir() / DB_NAME
