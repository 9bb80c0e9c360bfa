"""What the window remembers between sessions (QSettings, INI format, in the per-user config
folder of app.userdirs, under $TRIADCAL_HOME when set): geometry and dock layout, recent
files, the last folder of a file dialog, the last profile; the last session's fields and
device choices through app.gui.session_memory."""
from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings

from triadcal.app.userdirs import gui_settings_path

RECENT_FILES = 8


class WindowSettings:
    def __init__(self, path: Path | None = None):
        self.path = path or gui_settings_path()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._store = QSettings(str(self.path), QSettings.IniFormat)

    def sync(self) -> None:
        self._store.sync()

    # --- the window -------------------------------------------------------------------
    def save_window(self, window) -> None:
        self._store.setValue("window/geometry", window.saveGeometry())
        self._store.setValue("window/state", window.saveState())

    def restore_window(self, window) -> bool:
        """The saved geometry and dock layout; False when there is none."""
        geometry, state = self._store.value("window/geometry"), self._store.value("window/state")
        if not isinstance(geometry, QByteArray):
            return False
        window.restoreGeometry(geometry)
        if isinstance(state, QByteArray):
            window.restoreState(state)
        return True

    # --- files ------------------------------------------------------------------------
    def recent_files(self) -> list[str]:
        value = self._store.value("files/recent", [])
        return [value] if isinstance(value, str) else list(value or [])

    def add_recent(self, path) -> None:
        path = str(Path(path).resolve())
        files = [path] + [f for f in self.recent_files() if f != path]
        self._store.setValue("files/recent", files[:RECENT_FILES])
        self._store.setValue("files/last_folder", str(Path(path).parent))

    def last_folder(self) -> str:
        return str(self._store.value("files/last_folder", "") or "")

    # --- the session and its devices -----------------------------------------------
    def value(self, key: str, default: str = "", group: str = "session") -> str:
        return str(self._store.value(f"{group}/{key}", default))

    def set_value(self, key: str, value, group: str = "session") -> None:
        self._store.setValue(f"{group}/{key}", str(value))
