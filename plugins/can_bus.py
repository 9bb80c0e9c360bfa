"""The python-can bus that a CAN device's settings name (`wire.can_bus_settings`), opened
alike for the CAN and CANopen plugins, `triadcal emulate` and the tests."""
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
