"""Abort stops the stand and keeps the recording marked incomplete; pause holds the run."""
import numpy as np

from triadcal.app.recording.reader import read_recording
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.trajectory import HarmonicLaw

JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed


def prepared(window, connected, instant=True):
    c = window.controller
    c.instant = instant
    connected(c)
    c.settings.serial = "SN-7"
    c.settings.level_check = LevelCheck(30.0, 0.5)
    c.settings.dynamic_law = HarmonicLaw(oscillation_s=30.0)
    return c


def test_abort_mid_run_keeps_the_recording_marked_incomplete(qtbot, window, connected):
    # In real time: an instant run in the engine's process can end before an abort from here reaches it.
    # (tests/app/session/test_engine.py checks that the engine stops the stand.)
    c = prepared(window, connected, instant=False)
    seen = []

    def abort_once(what, elapsed, total, unit):
        seen.append(elapsed)
        if len(seen) == 3:
            c.abort()

    c.progress.connect(abort_once)
    with qtbot.waitSignal(c.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert c.run_procedures(("dynamic",))
    name, ok, message = blocker.args
    assert (name, ok, message) == ("calibration", False, "aborted")
    assert len(seen) >= 3 and max(seen) < 40.0  # stopped well before the trajectory's end
    assert "dynamic" not in c.session.results
    recording = next((c.recording_root).glob("*/dynamic"))
    assert not read_recording(recording).complete  # kept, and marked incomplete
    assert not window.run_panel.abort.isEnabled()


def test_pause_holds_the_run_until_resumed(qtbot, window, connected):
    c = prepared(window, connected)
    progress = []
    c.progress.connect(lambda what, elapsed, total, unit: progress.append(elapsed))
    assert c.run_procedures(("dynamic",))
    # Pause at once: waiting for a progress report first races the instant engine, which can
    # finish the whole trajectory before its report reaches this process.
    window.run_panel.pause.setChecked(True)
    qtbot.wait(300)  # reports already in flight arrive
    held = len(progress)
    qtbot.wait(300)  # the event loop runs on; a paused job reports nothing more
    assert c.busy and len(progress) == held and window.run_panel.pause.text() == "Resume"
    assert not progress or progress[-1] < 40.0
    with qtbot.waitSignal(c.job_finished, timeout=300_000) as blocker:
        window.run_panel.pause.setChecked(False)
    assert blocker.args[1], blocker.args[2]
    assert "dynamic" in c.session.results and len(progress) > held and np.isfinite(progress[-1])


def test_steps_say_so_when_the_devices_are_gone(qtbot, window, connected):
    wizard, c = window.wizard, window.controller
    connected(c)
    with qtbot.waitSignal(c.job_finished, timeout=JOB_TIMEOUT_MS):
        assert c.disconnect_devices()
    level = wizard.page_by_name("level")
    level.home_button.click()
    assert "not connected" in level.check.text() and not c.busy
    procedures = wizard.page_by_name("procedures")
    procedures.check_button.click()
    assert "not connected" in procedures.check.text() and not procedures.isComplete()
    assert not wizard.page_by_name("connect").isComplete()
