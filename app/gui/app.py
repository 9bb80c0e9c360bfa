"""The composition root of the GUI: plugins, profile, controller, main window."""
from __future__ import annotations

import logging
import logging.handlers
import sys

from triadcal import __version__
from triadcal.app.session.profile import load_profile
from triadcal.app.userdirs import logs_dir
from triadcal.plugins.manager import load_plugins

from .controller import SessionController
from .gc_policy import collect_in_the_gui_thread
from .high_dpi import app_icon, pass_scale_through


def build_main_window(profile_name: str = "sim", *, instant: bool | None = None, plugins=None, wizard: bool = True,
                      recording_root=None, memory=None):
    """The main window on a profile; `plugins` defaults to the installed ones (entry points);
    runs are recorded under `recording_root` (default: the per-user recordings folder, app/userdirs.py);
    `memory` is what the window remembers (default: app.gui.window_settings in the per-user config folder)."""
    from .main_window import MainWindow

    collect_in_the_gui_thread()  # before any worker thread exists (app/gui/gc_policy.py)
    profile = load_profile(profile_name)
    plugins = plugins if plugins is not None else load_plugins()
    window = MainWindow(SessionController(plugins, profile, instant, recording_root), memory)
    if wizard:
        window.show_wizard()
    return window


def log_to_file() -> None:
    """The session's log in the per-user logs folder, so a lab can send it with a fault report."""
    folder = logs_dir()
    folder.mkdir(parents=True, exist_ok=True)
    handler = logging.handlers.RotatingFileHandler(folder / "triadcal.log", maxBytes=2_000_000, backupCount=3,
                                                   encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logging.basicConfig(level=logging.INFO, handlers=[handler], force=True)


def run_gui(profile_name: str = "sim", instant: bool | None = None) -> int:
    from PySide6.QtWidgets import QApplication

    log_to_file()
    pass_scale_through()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("triadcal")
    app.setWindowIcon(app_icon())
    window = build_main_window(profile_name, instant=instant)
    window.show()
    logging.getLogger(__name__).info("triadcal %s: main window open on profile %s", __version__, profile_name)
    return app.exec()
