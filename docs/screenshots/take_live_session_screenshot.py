"""A screenshot of the estimate plots after a live 4-module session on the simulated devices.

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python docs/screenshots/take_live_session_screenshot.py

Connects the simulated devices (instant mode), chooses four modules of
resources/fixtures/example-8.json and runs the dynamic law (200 Hz, 60 s of oscillation):
every module's filter live, then the joint calibration. Shows the third module's live
estimates (the run panel's "estimates of" choice) and saves
docs/screenshots/10-live-session-estimates.png.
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

OUT = Path(__file__).resolve().parent / "10-live-session-estimates.png"


def main() -> int:
    from triadcal.app.gui.app import build_main_window
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.estimator.multi.fixture import Fixture
    from triadcal.estimator.runfile import LevelCheck
    from triadcal.estimator.trajectory import HarmonicLaw
    from triadcal.resources import resource_dir

    folder = Path(tempfile.mkdtemp(prefix="triadcal-shots-live-session-"))
    example = Fixture.load(resource_dir() / "fixtures" / "example-8.json")
    four = Fixture(example.serials[:4], example.R_nominal_mm[:4], "four of the example's")
    four.save(folder / "four.json")
    QApplication.instance() or QApplication(sys.argv[:1])
    window = build_main_window("sim", instant=True, wizard=False, recording_root=folder / "recordings")
    window.resize(1600, 1000)
    window.show()
    c = window.controller
    sim = {"preset": "table4-exp1", "seed": 3, "sample_rate_hz": 200.0}
    if not c.connect_devices({kind: DeviceChoice("sim", sim) for kind in ("stand", "module", "level")}):
        raise SystemExit("could not open the simulated devices")
    c.settings.fixture_path = folder / "four.json"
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
    window.run_panel.module.setCurrentText(four.serials[2])
    QTimer.singleShot(500, loop.quit)
    loop.exec()
    window.grab().save(str(OUT))
    print("saved", OUT)
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
