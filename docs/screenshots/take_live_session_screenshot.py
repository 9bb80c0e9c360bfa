"""Screenshots of the live plots after an 8-module session on the simulated devices.

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python docs/screenshots/take_live_session_screenshot.py

Connects the simulated devices (instant mode), chooses the eight modules of
resources/fixtures/example-8.json and runs the dynamic law (200 Hz, 60 s of oscillation):
every module's filter live, then the joint calibration. Saves the third module's live
estimates (the run panel's "estimates of" choice) as 10-live-session-estimates.png, and the
lever arm's dR x of every module on one plot (the "Across modules" tab) as
11-across-modules.png.
"""
from __future__ import annotations

import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")
# The window's remembered state (QSettings) in a folder of its own, not the user's.
os.environ["TRIADCAL_HOME"] = tempfile.mkdtemp(prefix="triadcal-shots-home-")
from PySide6.QtCore import QEventLoop, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT_ONE, OUT_ALL = HERE / "10-live-session-estimates.png", HERE / "11-across-modules.png"


def main() -> int:
    from triadcal.app.gui.app import build_main_window
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.estimator.model import LevelCheck
    from triadcal.estimator.multi.fixture_file import read_fixture
    from triadcal.estimator.trajectory import HarmonicLaw
    from triadcal.resources import resource_dir

    folder = Path(tempfile.mkdtemp(prefix="triadcal-shots-live-session-"))
    fixture = resource_dir() / "fixtures" / "example-8.json"
    serials = read_fixture(fixture).serials
    QApplication.instance() or QApplication(sys.argv[:1])
    window = build_main_window("sim", instant=True, wizard=False, recording_root=folder / "recordings")
    window.resize(1600, 1000)
    window.show()
    c = window.controller
    sim = {"preset": "table4-exp1", "seed": 3, "sample_rate_hz": 200.0}
    if not c.connect_devices({kind: DeviceChoice("sim", sim) for kind in ("stand", "module", "level")}):
        raise SystemExit("could not open the simulated devices")
    c.settings.fixture_path = fixture
    c.settings.level_check = LevelCheck(30.0, 0.5)
    c.settings.dynamic_law = replace(HarmonicLaw(), oscillation_s=60.0)
    loop = QEventLoop()
    outcome: dict = {}

    def done(name, ok, message):
        outcome.update(ok=ok, message=message)
        QTimer.singleShot(300, loop.quit)

    c.job_finished.connect(done)
    if not c.run_procedures(("dynamic",)):
        raise SystemExit("the session did not start")
    loop.exec()
    if not outcome["ok"]:
        raise SystemExit(f"the session failed: {outcome['message']}")
    window.tabs.setCurrentWidget(window.estimate_plots)
    window.run_panel.module.setCurrentText(serials[2])
    shot(window, loop, OUT_ONE)
    window.tabs.setCurrentWidget(window.module_plots)
    window.module_plots.parameter.setCurrentIndex(window.module_plots.parameter.findData("dR_x"))
    shot(window, loop, OUT_ALL)
    window.close()
    return 0


def shot(window, loop: QEventLoop, path: Path) -> None:
    """The window as drawn after the redraw timer has had its frames: the estimate plots are drawn
    every ESTIMATE_FRAMES-th frame, INSTANT_REDRAW_MS apart in instant mode."""
    from triadcal.app.gui.main_window import ESTIMATE_FRAMES, INSTANT_REDRAW_MS

    QTimer.singleShot(ESTIMATE_FRAMES * INSTANT_REDRAW_MS + 500, loop.quit)
    loop.exec()
    window.grab().save(str(path))
    print("saved", path)


if __name__ == "__main__":
    sys.exit(main())
