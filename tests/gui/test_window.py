"""The window around the wizard: keyboard navigation, the File and Help menus, what it remembers."""
import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QWizard

from triadcal import __version__
from triadcal.app.gui.window_settings import WindowSettings
from triadcal.estimator.dynamic import EstimateTrack, Regime
from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan

JOB_TIMEOUT_MS = 60_000


def press(qtbot, widget, key):
    qtbot.keyClick(widget, key)


def test_the_wizard_walks_with_the_keyboard_only(qtbot, window):
    wizard, controller = window.wizard, window.controller
    session = wizard.page_by_name("session")
    session.operator.setFocus()
    qtbot.keyClicks(session.operator, "K. Board")
    session.serial.setFocus()
    qtbot.keyClicks(session.serial, "SN 7")
    press(qtbot, session.serial, Qt.Key_Return)  # Enter = Next
    connect = wizard.page_by_name("connect")
    assert wizard.currentPage() is connect and controller.settings.serial == "SN 7"
    press(qtbot, wizard, Qt.Key_Return)  # the check has not passed: Enter does nothing
    assert wizard.currentPage() is connect
    connect.connect_button.setFocus()
    press(qtbot, connect.connect_button, Qt.Key_Space)  # a focused button: Space presses it
    connect.check_button.setFocus()
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS):
        press(qtbot, connect.check_button, Qt.Key_Space)
    assert connect.isComplete()
    press(qtbot, wizard, Qt.Key_Enter)
    assert wizard.currentPage() is wizard.page_by_name("level")
    press(qtbot, wizard, Qt.Key_Escape)  # Esc = Back, and the docked wizard stays
    assert wizard.currentPage() is connect and wizard.isVisible()
    press(qtbot, wizard, Qt.Key_Escape)
    assert wizard.currentPage() is session
    press(qtbot, wizard, Qt.Key_Escape)  # on the first page there is no back: nothing happens
    assert wizard.currentPage() is session and wizard.isVisible()
    assert wizard.button(QWizard.BackButton).isEnabled() is False or wizard.currentId() == wizard.startId()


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
    assert blocker.args[1] is False and "notes.txt: not a run" in blocker.args[2]
    # Recent files, newest first, in the menu and remembered.
    recent = window.memory.recent_files()
    assert recent[:2] == [str((folder / "notes.txt").resolve()), str((folder / "track.csv").resolve())]
    window._fill_recent()
    assert [a.text() for a in window.recent_menu.actions()][:2] == recent[:2]
    assert window.memory.last_folder() == str(folder.resolve())


def test_a_recording_opens_like_a_run(qtbot, window, tmp_path):
    from triadcal.estimator.trajectory import HarmonicLaw

    controller = window.controller
    assert controller.connect_devices()
    controller.settings.dynamic_law = HarmonicLaw(still_s=2.0, oscillation_s=3.0)
    with qtbot.waitSignal(controller.job_finished, timeout=JOB_TIMEOUT_MS):
        assert controller.run_procedures(("dynamic",))
    recording = controller.session.recordings["dynamic"]
    samples = controller.session.runs["dynamic"].samples
    controller.buffer.clear()
    opened = open_and_wait(qtbot, window, recording)
    assert opened.kind == "run" and opened.run.samples == pytest.approx(samples, abs=2)
    assert len(controller.buffer.snapshot()) == pytest.approx(samples, abs=2)


def test_the_window_remembers_its_geometry_recent_files_and_session(qtbot, sim_plugins, test_profile, tmp_path,
                                                                     per_user_folders):
    from triadcal.app.gui.app import build_main_window

    first = build_main_window(str(test_profile), plugins=sim_plugins, recording_root=tmp_path / "rec")
    qtbot.addWidget(first)
    assert first.memory.path.is_relative_to(per_user_folders)  # the test's folder, never the user's
    first.show()
    first.resize(1000, 700)
    size = (first.width(), first.height())
    assert size != (1500, 940)  # not the default size
    first.memory.add_recent(tmp_path / "a.csv")
    first.controller.settings.operator = "R. Emember"
    first.controller.settings.static_first = False
    state = first.saveState()
    first.close()
    second = build_main_window(str(test_profile), plugins=sim_plugins, recording_root=tmp_path / "rec")
    qtbot.addWidget(second)
    # The offscreen screen (800 px wide) clamps a restored width; the height and the dock layout come back as left.
    assert second.height() == size[1] != 940
    assert second.saveState() == state
    assert second.memory.recent_files() == [str((tmp_path / "a.csv").resolve())]
    assert second.controller.settings.operator == "R. Emember"
    assert second.wizard.page_by_name("session").operator.text() == "R. Emember"
    assert second.controller.settings.static_first is False
    assert WindowSettings(per_user_folders / "gui.ini").recent_files() == second.memory.recent_files()
    second.close()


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
