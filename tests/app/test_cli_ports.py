"""`triadcal ports` names ports as pyserial does on each platform.

This machine has no serial hardware, so the port list itself is stood in for by
pyserial's own ListPortInfo objects."""
from serial.tools.list_ports_common import ListPortInfo

from triadcal.app.cli import main


def test_ports_are_listed_by_device_name(monkeypatch, capsys):
    com3, usb0 = ListPortInfo("COM3", skip_link_detection=True), ListPortInfo("/dev/ttyUSB0", skip_link_detection=True)
    com3.description, com3.hwid = "USB Serial Port (COM3)", "USB VID:PID=0403:6001"
    monkeypatch.setattr("serial.tools.list_ports.comports", lambda: [usb0, com3])
    assert main(["ports"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("/dev/ttyUSB0") and lines[1].startswith("COM3        ")
    assert "USB Serial Port (COM3)" in lines[1] and "0403:6001" in lines[1]


def test_no_ports_is_said(monkeypatch, capsys):
    monkeypatch.setattr("serial.tools.list_ports.comports", lambda: [])
    assert main(["ports"]) == 0
    assert "no serial ports found" in capsys.readouterr().out
