"""Screenshot of step 5 while the search for the shortest plan runs: its progress bar and Cancel.

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python docs/screenshots/take_procedures_search_screenshot.py

Drives steps 1-4 on the simulated devices in instant mode as take_screenshots.py does, starts
the search, saves docs/screenshots/05-procedures-search.png a third of the way through it and
cancels it there.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from PySide6.QtCore import QEventLoop, QObject, Slot  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402
from take_screenshots import OUT, settle, wait_for_job  # noqa: E402  (sets the shots' own TRIADCAL_HOME)

NAME = "05-procedures-search"


class ShotPartWay(QObject):
    """In the GUI thread, after the page's own progress slot: grab the window a third of the way, then Cancel."""

    def __init__(self, window, procedures):
        super().__init__()
        self.window, self.procedures, self.taken = window, procedures, False

    @Slot(str, float, float, str)
    def seen(self, what, step, steps, _unit):
        if self.taken or what != "shortest plan" or step < steps / 3:
            return
        self.taken = True
        settle(100)  # the bar's repaint
        self.window.grab().save(str(OUT / f"{NAME}.png"))
        print("saved", OUT / f"{NAME}.png")
        self.procedures.cancel_button.click()


def main() -> int:
    from triadcal.app.gui.app import build_main_window

    QApplication.instance() or QApplication(sys.argv[:1])
    window = build_main_window("sim", instant=True, recording_root=Path(tempfile.mkdtemp(prefix="triadcal-shots-")))
    window.resize(1600, 1000)
    window.show()
    wizard, controller = window.wizard, window.controller
    page = wizard.page_by_name
    page("session").operator.setText("A. Tester")
    page("session").serial.setText("ADXL325-0042")
    wizard.next()
    wait_for_job(controller, page("connect").connect_button)
    wait_for_job(controller, page("connect").check_button)
    wizard.next()
    page("level").levelled.setChecked(True)
    wait_for_job(controller, page("level").home_button)
    wizard.next()
    wait_for_job(controller, page("extra").turn_button)
    wait_for_job(controller, page("extra").read_button)
    wizard.next()
    procedures = page("procedures")
    wait_for_job(controller, procedures.check_button)  # a job before: the run panel must not keep its progress
    settle()
    watcher = ShotPartWay(window, procedures)
    ended = QEventLoop()
    controller.job_finished.connect(lambda *_: ended.quit())
    controller.progress.connect(watcher.seen)
    procedures.search_button.click()
    ended.exec()
    if not watcher.taken:
        raise SystemExit("the search ended before a third of it was shown")
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
