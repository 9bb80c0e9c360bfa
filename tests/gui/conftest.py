"""GUI fixtures: the main window on the simulated devices in instant mode, closed at teardown."""
import json

import pytest

import triadcal.plugins.level_manual.plugin as level_manual_plugin
import triadcal.plugins.sim.plugin as sim_plugin
from triadcal.plugins.manager import load_plugins

# Fast but faithful: 200 Hz instead of 1 kHz keeps every step of the filter and the dwells.
SIM_SETTINGS = {"preset": "table4-exp1", "seed": 3, "sample_rate_hz": 200.0}


@pytest.fixture(autouse=True)
def per_user_folders(tmp_path, monkeypatch):
    """Every per-user folder, the window's QSettings among them, in the test's own folder: never the user's."""
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "home"))
    return tmp_path / "home"


@pytest.fixture
def sim_plugins():
    return load_plugins(discover=False, extra={"sim": sim_plugin, "level_manual": level_manual_plugin})


@pytest.fixture
def test_profile(tmp_path):
    doc = {"profile": "test-sim", "instant": True,
           # Angle telemetry at the sample rate: no interpolation error in the lever-arm check.
           "stand": {"device": "sim", "settings": dict(SIM_SETTINGS, angle_rate_hz=200.0)},
           "module": {"device": "sim", "settings": dict(SIM_SETTINGS)},
           "level": {"device": "sim", "settings": dict(SIM_SETTINGS)},
           "session": {"accuracy_class_mg": 10.0, "range_g": 2.0}}
    path = tmp_path / "test-sim.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.fixture
def window(qtbot, sim_plugins, test_profile, tmp_path):
    from triadcal.app.gui.app import build_main_window

    win = build_main_window(str(test_profile), plugins=sim_plugins, recording_root=tmp_path / "recordings")
    qtbot.addWidget(win)
    win.show()
    yield win
    win.close()  # closeEvent: stops every worker thread (quit + wait) and closes the devices
    assert not win.controller.busy


JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed


def connect_and_wait(qtbot, controller, choices=None):
    """Connect the devices in the engine's process and wait until they are."""
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        assert controller.connect_devices(choices)
    assert blocker.args[:2] == ["connect", True], blocker.args
    return controller.devices


@pytest.fixture
def connected(qtbot):
    """connect_and_wait, for a test's own controller."""
    return lambda controller, choices=None: connect_and_wait(qtbot, controller, choices)


def click_and_wait(qtbot, controller, button):
    """Click a step's button and wait for the job it starts to succeed."""
    from PySide6.QtCore import Qt

    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        qtbot.mouseClick(button, Qt.LeftButton)
    name, ok, message = blocker.args
    assert ok, f"{name}: {message}"


def walk_to_the_extra_step(qtbot, window, serial="SN 0042"):
    """Steps 1 to 3 as a person takes them: the session, connect and check, home, the levelling ticked."""
    wizard, controller = window.wizard, window.controller
    session = wizard.page_by_name("session")
    session.operator.setText("A. Tester")
    session.serial.setText(serial)
    wizard.next()
    connect = wizard.page_by_name("connect")
    click_and_wait(qtbot, controller, connect.connect_button)
    click_and_wait(qtbot, controller, connect.check_button)
    wizard.next()
    level = wizard.page_by_name("level")
    click_and_wait(qtbot, controller, level.home_button)
    level.levelled.setChecked(True)  # the engineer believes the stand level within the class's 2'
    wizard.next()
    return wizard.page_by_name("extra")
