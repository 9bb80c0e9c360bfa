"""Opening the python-can bus a CAN device's settings name (`wire.can_bus_settings`), for
the CAN and CANopen drivers and their emulators' tests alike."""
from __future__ import annotations

import can

from .api import DeviceDisconnected


def open_bus(interface: str, channel: str, bitrate: int | None = None, device: str = "stand-can") -> can.BusABC:
    """A python-can bus from explicit settings; config files and CAN_* variables are ignored."""
    kwargs = {"bitrate": bitrate} if bitrate else {}
    try:
        return can.Bus(interface=interface, channel=channel, ignore_config=True, **kwargs)
    except (can.CanError, ImportError, NotImplementedError, OSError, ValueError) as exc:
        raise DeviceDisconnected(f"{device}: cannot open CAN interface {interface!r} channel {channel!r}: {exc}") \
            from None
