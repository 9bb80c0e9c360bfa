"""The Devices panel tells what it has not got: no serial ports (and how to list them again),
and why the last connect failed, in the panel itself until a connect succeeds."""
import pytest
import serial.tools.list_ports
from PySide6.QtCore import Qt
from serial.tools.list_ports_common import ListPortInfo

import triadcal.plugins.level_manual.plugin as level_manual_plugin
import triadcal.plugins.sim.plugin as sim_plugin
import triadcal.plugins.stand_serial.plugin as stand_serial_plugin
from triadcal.app.gui.device_panel import DevicePanel
from triadcal.app.session.profile import load_profile
from triadcal.plugins.manager import load_plugins

SCREENSHOT = "/tmp/device-panel-{}.png"


@pytest.fixture
def plugins():
    return load_plugins(discover=False, extra={"sim": sim_plugin, "level_manual": level_manual_plugin,
                                               "stand_serial": stand_serial_plugin})


@pytest.fixture
def ports(monkeypatch):
    """The serial ports this computer has, as the test says (pyserial's own listing patched)."""
    found: list[ListPortInfo] = []
    monkeypatch.setattr(serial.tools.list_ports, "comports", lambda *args, **kwargs: list(found))
    return found


def adapter(device: str) -> ListPortInfo:
    port = ListPortInfo(device, skip_link_detection=True)
    port.description, port.hwid = "FT232R USB UART", "USB VID:PID=0403:6001"
    return port


def test_no_serial_port_is_said_and_refresh_lists_them_again(qtbot, plugins, ports):
    panel = DevicePanel(plugins.registry, load_profile("sim"))
    qtbot.addWidget(panel)
    panel.resize(480, 1000)
    panel.show()
    panel.combos["stand"].setCurrentText("stand-serial")
    field = panel.settings._fields["url"]
    url = field.editor
    qtbot.waitUntil(field.widget.isVisible)  # a row added to a shown form is shown by the event loop
    assert field.port_hint.isVisible() and field.port_hint.text().startswith("No serial ports found")
    assert "press Refresh" in field.port_hint.text()
    assert url.count() == 1 and url.itemText(0) == "no serial ports found"
    assert not url.model().item(0).isEnabled()  # said, not offered
    assert url.currentText() == ""
    panel.grab().save(SCREENSHOT.format("no-ports"))
    ports.append(adapter("/dev/ttyUSB0"))
    refresh = next(b for b in field.widget.findChildren(type(panel.connect_button)) if b.text() == "Refresh")
    qtbot.mouseClick(refresh, Qt.LeftButton)
    assert not field.port_hint.isVisible()
    assert [url.itemText(i) for i in range(url.count())] == ["/dev/ttyUSB0"]
    assert url.itemData(0, Qt.ToolTipRole) == "FT232R USB UART [USB VID:PID=0403:6001]"
    assert url.currentText() == ""  # listing does not choose a port for the engineer
    ports.clear()
    url.showPopup()  # opening the list lists again too
    url.hidePopup()
    assert field.port_hint.isVisible() and url.itemText(0) == "no serial ports found"


def test_a_refused_connect_is_explained_in_the_panel_until_one_succeeds(qtbot, plugins, test_profile, tmp_path):
    from triadcal.app.gui.app import build_main_window

    window = build_main_window(str(test_profile), plugins=plugins, recording_root=tmp_path / "recordings")
    qtbot.addWidget(window)
    window.show()
    panel = window.device_panel
    missing = tmp_path / "no-such-port"
    panel.combos["stand"].setCurrentText("stand-serial")
    panel.settings.editor("url").setCurrentText(str(missing))
    assert not panel.failure.isVisible()
    with qtbot.waitSignal(window.controller.job_finished, timeout=60_000):
        qtbot.mouseClick(panel.connect_button, Qt.LeftButton)
    assert window.controller.devices is None and panel.status.text() == "not connected"
    assert panel.failure.isVisible()
    assert panel.failure.text().startswith(f"connect failed: stand-serial: cannot open {missing}")
    assert "#c0392b" in panel.failure.styleSheet()  # red, as the form's refusals
    panel.grab().save(SCREENSHOT.format("connect-failed"))
    panel.combos["stand"].setCurrentText("sim")
    with qtbot.waitSignal(window.controller.job_finished, timeout=60_000):
        qtbot.mouseClick(panel.connect_button, Qt.LeftButton)
    assert window.controller.devices is not None and panel.status.text().startswith("connected: stand: sim")
    assert not panel.failure.isVisible() and panel.failure.text() == ""
    window.close()
