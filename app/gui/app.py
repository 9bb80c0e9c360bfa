"""The composition root of the GUI: plugins, profile, controller, main window."""
from __future__ import annotations

import sys

from plugins.manager import load_plugins

from .controller import SessionController
from .profile import load_profile


def build_main_window(profile_name: str = "sim", *, instant: bool | None = None, plugins=None, wizard: bool = True,
                      recording_root=None):
    """The main window on a profile; `plugins` defaults to the installed ones (entry points);
    runs are recorded under `recording_root` (default ~/triadcal/recordings)."""
    from .main_window import MainWindow

    profile = load_profile(profile_name)
    plugins = plugins if plugins is not None else load_plugins()
    window = MainWindow(SessionController(plugins, profile, instant, recording_root))
    if wizard:
        window.show_wizard()
    return window


def run_gui(profile_name: str = "sim", instant: bool | None = None) -> int:
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("triadcal")
    window = build_main_window(profile_name, instant=instant)
    window.show()
    return app.exec()
