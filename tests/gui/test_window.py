"""The window around the wizard: keyboard navigation, the File and Help menus, what it remembers."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QApplication

from triadcal import __version__
from triadcal.app.gui.session_memory import recall_devices, recall_session, remember_devices
from triadcal.app.gui.window_settings import WindowSettings
from triadcal.app.session.formats import get_reader
from triadcal.app.session.profile import DeviceChoice
from triadcal.app.session.settings import SessionSettings
from triadcal.estimator.dynamic import EstimateTrack, Regime
from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan

sys.path.insert(0, str(Path(__file__).parents[1] / "app" / "session"))
from format_files import write_one_of_each  # noqa: E402

JOB_TIMEOUT_MS = 300_000  # a guard against a hung job, not a measure of speed


def focused():
    return QApplication.focusWidget()


def press(qtbot, key):
    """A key as the keyboard sends it: to the widget that has the focus."""
    qtbot.keyClick(focused(), key)


def type_in(qtbot, text):
    qtbot.keyClicks(focused(), text)


def tab_to(qtbot, target, presses=40):
    """Tab through the focus chain until `target` has the focus."""
    for _ in range(presses):
        if focused() is target:
            return
        press(qtbot, Qt.Key_Tab)
    chain = [focused()]
    while chain[-1].parentWidget() is not None:
        chain.append(chain[-1].parentWidget())
    assert focused() is target, f"Tab never reached {target}: {[type(w).__name__ for w in chain]}"


def press_and_wait(qtbot, controller, key=Qt.Key_Space):
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        press(qtbot, key)
    assert blocker.args[1], blocker.args


def test_the_wizard_walks_with_the_keyboard_only(qtbot, window, tmp_path):
    """Every step, static method only, with Tab, Space, typed text, Enter = Next and Esc = Back."""
    wizard, controller = window.wizard, window.controller
    window.activateWindow()
    qtbot.waitUntil(lambda: focused() is not None and wizard.isAncestorOf(focused()), timeout=10_000)
    session = wizard.page_by_name("session")
    tab_to(qtbot, session.operator)
    type_in(qtbot, "K. Board")
    tab_to(qtbot, session.serial)
    type_in(qtbot, "SN 7")
    press(qtbot, Qt.Key_Return)  # Enter = Next
    connect = wizard.page_by_name("connect")
    assert wizard.currentPage() is connect and controller.settings.serial == "SN 7"
    tab_to(qtbot, connect.connect_button)
    press_and_wait(qtbot, controller)  # a focused button: Space presses it
    press(qtbot, Qt.Key_Return)  # the check has not passed: Enter does nothing (and presses no button)
    assert wizard.currentPage() is connect and controller.stream_check is None
    tab_to(qtbot, connect.check_button)
    press_and_wait(qtbot, controller)
    press(qtbot, Qt.Key_Enter)
    level = wizard.page_by_name("level")
    assert wizard.currentPage() is level
    press(qtbot, Qt.Key_Escape)  # Esc = Back, and the docked wizard stays
    assert wizard.currentPage() is connect and wizard.isVisible()
    press(qtbot, Qt.Key_Return)
    assert wizard.currentPage() is level

    tab_to(qtbot, level.levelled)
    press(qtbot, Qt.Key_Space)
    tab_to(qtbot, level.home_button)
    press_and_wait(qtbot, controller)
    press(qtbot, Qt.Key_Return)
    extra = wizard.page_by_name("extra")
    tab_to(qtbot, extra.turn_button)
    press_and_wait(qtbot, controller)
    tab_to(qtbot, extra.value)
    press(qtbot, Qt.Key_End)
    for _ in range(3):
        press(qtbot, Qt.Key_Backspace)
    type_in(qtbot, "1.5")
    tab_to(qtbot, extra.accept_button)
    press(qtbot, Qt.Key_Space)
    assert controller.settings.level_check.delta_psi_minus_delta_lambda2_arcmin == 1.5
    press(qtbot, Qt.Key_Return)

    procedures = wizard.page_by_name("procedures")
    assert wizard.currentPage() is procedures
    tab_to(qtbot, procedures.positions)
    press(qtbot, Qt.Key_Up)  # 12 -> 6 positions
    tab_to(qtbot, procedures.dwell)  # a spin box reached by Tab has its text selected: typing replaces it
    type_in(qtbot, "8")
    tab_to(qtbot, procedures.move)
    type_in(qtbot, "4")  # the fastest move within the stand's 100 deg/s
    tab_to(qtbot, procedures.dynamic)
    press(qtbot, Qt.Key_Space)  # the static method only
    tab_to(qtbot, procedures.check_button)
    press_and_wait(qtbot, controller)
    press(qtbot, Qt.Key_Return)
    assert controller.settings.static_plan.duration_s == 68.0 and controller.settings.dynamic_law is None

    run = wizard.page_by_name("run")
    assert wizard.currentPage() is run
    tab_to(qtbot, run.start_button)
    press_and_wait(qtbot, controller)
    assert set(controller.session.results) == {"static"}
    press(qtbot, Qt.Key_Return)
    assert wizard.currentPage() is wizard.page_by_name("results")
    assert window.tabs.currentWidget() is window.results
    press(qtbot, Qt.Key_Return)

    save = wizard.page_by_name("save")
    assert wizard.currentPage() is save
    tab_to(qtbot, save.folder)
    press(qtbot, Qt.Key_End)
    type_in(qtbot, "-keyboard")
    for what in (save.report, save.recording, save.history):  # the calibration file alone: the rest has its tests
        tab_to(qtbot, what)
        press(qtbot, Qt.Key_Space)
    tab_to(qtbot, save.save_button)
    press_and_wait(qtbot, controller)
    assert save.isComplete() and (Path(save.folder.text()) / "SN_7.cal.json").exists()
    press(qtbot, Qt.Key_Return)  # the last step: Enter does nothing
    assert wizard.currentPage() is save


@pytest.fixture
def files(tmp_path):
    """A static run with its sidecar, its result JSON and a small estimate track, written as the app writes them."""
    rng = np.random.default_rng(11)
    config = with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(6, dwell_s=8.0, move_s=4.0),
                            sample_rate_hz=100.0)
    sim = simulate(config, rng)
    write_run(tmp_path / "run.csv", sim.run)
    result = calibrate_static(sim.run)
    result.save(tmp_path / "static-result.json")
    track = EstimateTrack(("W0_x", "K_x"))
    for k in range(20):
        track.append(0.1 * k, Regime.STILL if k < 10 else Regime.OSCILLATION, [1500.0 + k, 174.0], [1.0 / (k + 1), 0.1])
    track.to_csv(tmp_path / "track.csv")
    return tmp_path, sim, result


def open_and_wait(qtbot, window, path):
    with qtbot.waitSignal(window.controller.file_opened, timeout=JOB_TIMEOUT_MS) as blocker:
        assert window.open_path(path)
    return blocker.args[0]


def test_file_open_shows_a_run_a_result_and_a_track_without_a_stand(qtbot, window, files):
    folder, sim, result = files
    assert window.controller.devices is None
    opened = open_and_wait(qtbot, window, folder / "run.csv")
    assert opened.kind == "run" and window.tabs.currentWidget() is window.traces
    x, y = window.traces.curves[0].getData()  # wx over the run's last 60 s
    assert x[-1] == pytest.approx(sim.run.t[-1] - sim.run.t[0]) and len(x) > 100
    open_and_wait(qtbot, window, folder / "static-result.json")
    assert window.tabs.currentWidget() is window.results
    rows = [window.results.estimates.item(r, 0).text() for r in range(window.results.estimates.rowCount())]
    assert set(rows) == {"static"}
    open_and_wait(qtbot, window, folder / "track.csv")
    assert window.tabs.currentWidget() is window.estimate_plots
    t, v = window.estimate_plots.curves["W0_x"][0].getData()
    nominal = window.controller.settings.nominal
    assert len(t) == 20 and v[-1] == pytest.approx((1519.0 - nominal.W0[0]) / nominal.K[0] * 1e3)
    assert [s[2] for s in window.controller.estimates.regime_spans()] == ["I", "II"]
    # A file of no known kind: one line in the log, nothing raised.
    (folder / "notes.txt").write_text("hello")
    log = []
    window.controller.log.connect(log.append)
    with qtbot.waitSignal(window.controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
        window.open_path(folder / "notes.txt")
    assert blocker.args[1] is False and "notes.txt: not a file triadcal reads" in blocker.args[2]
    # Recent files, newest first, in the menu and remembered.
    recent = window.memory.recent_files()
    assert recent[:2] == [str((folder / "notes.txt").resolve()), str((folder / "track.csv").resolve())]
    window._fill_recent()
    assert [a.text() for a in window.recent_menu.actions()][:2] == recent[:2]
    assert window.memory.last_folder() == str(folder.resolve())


def test_a_recording_opens_like_a_run(qtbot, window, tmp_path, connected):
    from triadcal.estimator.trajectory import HarmonicLaw

    controller = window.controller
    connected(controller)
    controller.settings.dynamic_law = HarmonicLaw(still_s=2.0, oscillation_s=3.0)
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS):
        assert controller.run_procedures(("dynamic",))
    recording = controller.session.recordings["dynamic"]
    samples = controller.session.results["dynamic"].samples
    controller.buffer.clear()
    opened = open_and_wait(qtbot, window, recording)
    assert opened.kind == "recording" and opened.run.samples == pytest.approx(samples, abs=2)
    assert len(controller.buffer.snapshot()) == pytest.approx(samples, abs=2)


@pytest.fixture(scope="module")
def kinds(tmp_path_factory):
    """One file of every kind triadcal reads, by its format's name."""
    return {name: path for name, path in reversed(write_one_of_each(tmp_path_factory.mktemp("kinds")))}


def test_file_open_shows_a_sidecar_s_run_and_a_calibration_file_s_result(qtbot, window, kinds):
    opened = open_and_wait(qtbot, window, kinds["run's sidecar"])
    assert opened.path == kinds["run"] and window.tabs.currentWidget() is window.traces
    assert len(window.controller.buffer.snapshot()) == opened.run.samples
    opened = open_and_wait(qtbot, window, kinds["calibration file"])
    assert opened.kind == "calibration file of module SN-7" and window.tabs.currentWidget() is window.results
    rows = [window.results.estimates.item(r, 0).text() for r in range(window.results.estimates.rowCount())]
    assert set(rows) == {"static"}


def test_file_open_of_a_kind_the_window_does_not_show_says_what_to_do_with_it(qtbot, window, kinds):
    for name in ("stand result", "trajectory file", "fixture file"):
        with qtbot.waitSignal(window.controller.job_finished, timeout=JOB_TIMEOUT_MS) as blocker:
            assert window.open_path(kinds[name])
        _, ok, message = blocker.args
        assert not ok and message.startswith(f"{kinds[name].name} is a {name}, which the window does not show: ")
        assert message.endswith(get_reader(kinds[name]).use_for(kinds[name])) and "Error" not in message


def drag(event_type, mime):
    return event_type(QPointF(20, 20), Qt.CopyAction, mime, Qt.LeftButton, Qt.NoModifier)


def test_a_file_dropped_on_the_window_opens_as_file_open_opens_it(qtbot, window, kinds):
    files = QMimeData()
    files.setUrls([QUrl.fromLocalFile(str(kinds["calibration file"])), QUrl.fromLocalFile(str(kinds["run"]))])
    enter = drag(QDragEnterEvent, files)
    QApplication.sendEvent(window, enter)
    assert enter.isAccepted()
    drop = drag(QDropEvent, files)
    with qtbot.waitSignal(window.controller.file_opened, timeout=JOB_TIMEOUT_MS) as blocker:
        QApplication.sendEvent(window, drop)
    assert drop.isAccepted() and blocker.args[0].path == kinds["calibration file"]  # the first one only
    assert window.tabs.currentWidget() is window.results
    assert window.memory.recent_files()[0] == str(kinds["calibration file"].resolve())
    text = QMimeData()
    text.setText("not a file")
    refused = drag(QDragEnterEvent, text)
    QApplication.sendEvent(window, refused)
    assert not refused.isAccepted()


def test_the_window_remembers_its_geometry_recent_files_session_and_devices(qtbot, sim_plugins, test_profile,
                                                                              tmp_path, per_user_folders):
    from triadcal.app.gui.app import build_main_window

    first = build_main_window(str(test_profile), plugins=sim_plugins, recording_root=tmp_path / "rec")
    qtbot.addWidget(first)
    assert first.memory.path.is_relative_to(per_user_folders)  # the test's folder, never the user's
    first.show()
    first.resize(1000, 700)
    size = (first.width(), first.height())
    assert size != (1500, 940)  # not the default size
    first.memory.add_recent(tmp_path / "a.csv")
    settings = first.controller.settings
    settings.operator, settings.serial, settings.static_first = "R. Emember", "SN 9", False
    settings.K_nominal, settings.known_dR_mm, settings.coverage_k = (170.0, 171.0, 172.0), (1.0, 2.0, 3.0), 3.0
    manual_level = DeviceChoice("manual", {"value_arcmin": 1.5, "sigma_arcmin": 0.25})
    first.device_panel.show_choices({"level": manual_level})
    with qtbot.waitSignal(first.controller.job_finished, timeout=JOB_TIMEOUT_MS):
        qtbot.mouseClick(first.device_panel.connect_button, Qt.LeftButton)  # what is connected is remembered
    assert first.controller.devices is not None
    state = first.saveState()
    first.close()
    second = build_main_window(str(test_profile), plugins=sim_plugins, recording_root=tmp_path / "rec")
    qtbot.addWidget(second)
    # The offscreen screen (800 px wide) clamps a restored width; the height and the dock layout come back as left.
    assert second.height() == size[1] != 940
    assert second.saveState() == state
    assert second.memory.recent_files() == [str((tmp_path / "a.csv").resolve())]
    recalled = second.controller.settings
    assert (recalled.operator, recalled.serial, recalled.static_first) == ("R. Emember", "SN 9", False)
    assert (recalled.K_nominal, recalled.known_dR_mm, recalled.coverage_k) == ((170.0, 171.0, 172.0), (1.0, 2.0, 3.0),
                                                                               3.0)
    session = second.wizard.page_by_name("session")
    assert (session.operator.text(), session.serial.text()) == ("R. Emember", "SN 9")
    assert session.K() == (170.0, 171.0, 172.0)
    assert session.known_offset.isChecked() and session.dR() == (1.0, 2.0, 3.0)
    choices = second.device_panel.choices()
    assert choices["level"] == manual_level and choices["stand"].device == "sim"
    assert WindowSettings(per_user_folders / "gui.ini").recent_files() == second.memory.recent_files()
    second.close()


def test_what_is_recalled_skips_what_no_longer_fits(sim_plugins, tmp_path):
    """An injected settings file: a plugin since removed, a setting it lost, a value of the wrong type."""
    memory = WindowSettings(tmp_path / "lab.ini")
    remember_devices({"stand": DeviceChoice("serial-stand", {"port": "/dev/ttyUSB0"}),
                      "level": DeviceChoice("manual", {"value_arcmin": 2.0, "gone": 1, "config": object()})},
                     "lab", memory)
    memory.set_value("range_g", json.dumps("two"))
    memory.set_value("operator", "not JSON")
    memory.set_value("serial", json.dumps("SN 3"))
    memory.sync()
    again = WindowSettings(tmp_path / "lab.ini")
    recalled = recall_devices("lab", again, sim_plugins.registry)
    assert recalled == {"level": DeviceChoice("manual", {"value_arcmin": 2.0})}
    assert recall_devices("another profile", again, sim_plugins.registry) == {}
    settings = SessionSettings(operator="default")
    recall_session(settings, again)
    assert (settings.operator, settings.serial, settings.range_g) == ("default", "SN 3", 2.0)


def test_help_about_names_every_version(window):
    import numpy
    from PySide6.QtCore import qVersion

    text = window.about_text()
    assert f"triadcal {__version__}" in text and f"Qt {qVersion()}" in text and f"numpy {numpy.__version__}" in text
    for status in window.controller.plugins.statuses:
        assert f"{status.name} {status.version}" in text
    menus = [a.text() for a in window.menuBar().actions()]
    assert menus == ["&File", "&Tools", "&Help"]


def test_the_gui_command_reopens_the_last_profile(monkeypatch, test_profile):
    import triadcal.app.gui.app
    from triadcal.app.cli import main

    calls = []
    monkeypatch.setattr(triadcal.app.gui.app, "run_gui", lambda profile, instant=None: calls.append(profile) or 0)
    assert main(["gui", "--profile", str(test_profile)]) == 0
    assert main(["gui"]) == 0
    test_profile.unlink()  # gone since: back to the simulated devices, no error
    assert main(["gui"]) == 0
    assert calls == [str(test_profile), str(test_profile.resolve()), "sim"]
