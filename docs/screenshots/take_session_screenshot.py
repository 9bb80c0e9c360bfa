"""A screenshot of the Results tab with an 8-module session (resources/fixtures/example-8.json).

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python docs/screenshots/take_session_screenshot.py

Simulates the fixture's session (a short run at 200 Hz), opens the folder in the window
(calibrated with the dynamic method in a worker) and saves docs/screenshots/09-session-8-modules.png.
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")
# The window's remembered state (QSettings) in a folder of its own, not the user's.
os.environ["TRIADCAL_HOME"] = tempfile.mkdtemp(prefix="triadcal-shots-home-")
from PySide6.QtCore import QEventLoop, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

OUT = Path(__file__).resolve().parent / "09-session-8-modules.png"
SHORT = ["--rate-hz", "200", "--still-s", "2", "--oscillation-s", "90"]


def main() -> int:
    from triadcal.app.cli import main as cli
    from triadcal.app.gui.app import build_main_window
    from triadcal.resources import resource_dir

    folder = Path(tempfile.mkdtemp(prefix="triadcal-shots-session-")) / "session"
    fixture = resource_dir() / "fixtures" / "example-8.json"
    if cli(["simulate", "--fixture", str(fixture), "--seed", "8", "--out", str(folder), *SHORT]) != 0:
        return 1
    QApplication.instance() or QApplication(sys.argv[:1])
    window = build_main_window("sim", instant=True, recording_root=folder.parent / "recordings")
    window.resize(1600, 1000)
    window.show()
    loop = QEventLoop()
    outcome: dict = {}

    def done(name, ok, message):
        outcome.update(ok=ok, message=message)
        QTimer.singleShot(500, loop.quit)   # layouts and the table's column widths first

    window.controller.job_finished.connect(done)
    window.open_path(folder)
    loop.exec()
    if not outcome["ok"]:
        raise SystemExit(f"opening the session failed: {outcome['message']}")
    window.grab().save(str(OUT))
    print("saved", OUT)
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
