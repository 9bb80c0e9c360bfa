"""Screenshots of the main window at every wizard step, the virtual lab and the calculator.

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python docs/screenshots/take_screenshots.py

Runs the wizard on the simulated devices in instant mode (static and dynamic, every default as a new
user takes them, with the Estimates tab in front from the start), saving docs/screenshots/<step>.png
as it goes.
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")
# The window's remembered state (QSettings) and recordings in a folder of their own, not the user's.
os.environ["TRIADCAL_HOME"] = tempfile.mkdtemp(prefix="triadcal-shots-home-")
ROOT = Path(__file__).resolve().parents[2]
from PySide6.QtCore import QEventLoop, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

OUT = Path(__file__).resolve().parent


def settle(ms: int = 300) -> None:
    """Let the event loop run (layouts, the redraw timer) for a while."""
    loop = QEventLoop()
    QTimer.singleShot(ms, loop.quit)
    loop.exec()


def wait_for_job(controller, button) -> None:
    loop = QEventLoop()
    outcome = {}

    def done(name, ok, message):
        outcome.update(name=name, ok=ok, message=message)
        loop.quit()

    controller.job_finished.connect(done)
    button.click()
    loop.exec()
    controller.job_finished.disconnect(done)
    if not outcome["ok"]:
        raise SystemExit(f"{outcome['name']} failed: {outcome['message']}")


def shot(widget, name: str) -> None:
    settle()
    widget.grab().save(str(OUT / f"{name}.png"))
    print("saved", OUT / f"{name}.png")


def main() -> int:
    from triadcal.app.gui.app import build_main_window

    QApplication.instance() or QApplication(sys.argv[:1])
    window = build_main_window("sim", instant=True, recording_root=Path(tempfile.mkdtemp(prefix="triadcal-shots-")))
    window.resize(1600, 1000)
    window.show()
    window.tabs.setCurrentWidget(window.estimate_plots)  # in front before there is anything to draw
    wizard, controller = window.wizard, window.controller
    page = wizard.page_by_name
    shot(window, "01-session")
    page("session").operator.setText("A. Tester")
    page("session").serial.setText("ADXL325-0042")
    page("session").known_offset.setChecked(True)
    for box, value in zip(page("session").dR_row.findChildren(type(page("session").range_g)), (15.0, 9.0, 5.0)):
        box.setValue(value)
    shot(window, "01-session-filled")
    wizard.next()
    wait_for_job(controller, page("connect").connect_button)
    wait_for_job(controller, page("connect").check_button)
    shot(window, "02-connect")
    wizard.next()
    page("level").levelled.setChecked(True)
    wait_for_job(controller, page("level").home_button)
    shot(window, "03-level-home")
    wizard.next()
    wait_for_job(controller, page("extra").turn_button)
    wait_for_job(controller, page("extra").read_button)
    shot(window, "04-extra-step")
    wizard.next()
    procedures = page("procedures")
    # Every default, as a new user takes them: the first check proposes the oscillation that meets the
    # requirement (docs/screenshots/take_procedures_search_screenshot.py shows the shortest-plan search).
    wait_for_job(controller, procedures.check_button)
    shot(window, "05-procedures")
    wizard.next()
    wait_for_job(controller, page("run").start_button)
    window.tabs.setCurrentWidget(window.traces)
    window.redraw(force=True)
    shot(window, "06-run-live-streams")
    window.tabs.setCurrentWidget(window.estimate_plots)
    window.redraw(force=True)
    shot(window, "06-run-estimates")
    wizard.next()
    window.tabs.setCurrentWidget(window.results)
    shot(window, "07-results")
    window.results.views.setCurrentIndex(1)
    shot(window, "07-results-side-by-side")
    window.results.views.setCurrentIndex(2)
    shot(window, "07-results-budget")
    window.results.views.setCurrentIndex(0)
    wizard.next()
    save = page("save")
    save.folder.setText(tempfile.mkdtemp(prefix="triadcal-shots-"))
    wait_for_job(controller, save.save_button)
    window.tabs.setCurrentWidget(window.log_view)
    shot(window, "08-save")
    window.tabs.setCurrentWidget(window.plugin_list)
    window.device_dock.raise_()
    shot(window, "main-window-devices-plugins")

    from triadcal.app.gui.requirements_dialog import RequirementsDialog

    dialog = RequirementsDialog(window)
    dialog.show()
    shot(dialog, "requirements-calculator")
    dialog.close()
    try:
        from triadcal.app.gui.virtual_lab import VirtualLabDialog
    except ImportError:
        VirtualLabDialog = None
    if VirtualLabDialog is not None:
        lab = VirtualLabDialog(controller, window)
        lab.show()
        lab.preset.setCurrentText("table4-exp2")
        shot(lab, "virtual-lab")
        wait_for_job(controller, lab.run_button)
        shot(lab, "virtual-lab-done")
        lab.close()
        window.tabs.setCurrentWidget(window.results)
        shot(window, "virtual-lab-results")
        window.tabs.setCurrentWidget(window.estimate_plots)
        window.redraw(force=True)
        shot(window, "virtual-lab-estimates")
    window.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
