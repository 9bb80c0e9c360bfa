"""`triadcal ports`: the serial ports of this computer, named as pyserial names them
(COM3 on Windows, /dev/ttyUSB0 on Linux, /dev/cu.usbserial-… on macOS)."""
from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from serial.tools.list_ports_common import ListPortInfo


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("List this computer's serial ports (device, description, hardware id) "
                     "as a serial device's 'url' setting takes them.")
    p.set_defaults(func=run)


def serial_ports() -> list[ListPortInfo]:
    """This computer's serial ports (pyserial's ListPortInfo), by device name: the command's
    list and the Devices panel's."""
    from serial.tools.list_ports import comports

    return sorted(comports(), key=lambda port: port.device)


def run(args: argparse.Namespace) -> int:
    ports = serial_ports()
    if not ports:
        print("no serial ports found (a USB adapter may need its driver; sockets and loop:// need none)")
        return 0
    width = max(len(port.device) for port in ports)
    for port in ports:
        print(f"{port.device.ljust(width)}  {port.description}  [{port.hwid}]")
    return 0
