"""The `stand_serial` plugin's hook: the serial stand driver and its settings."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.wire import device_time_sync

SETTINGS = {"url": "", "baudrate": 115200, "telemetry_hz": 100.0, "timeout_s": 1.0, "max_corrupt_lines": 0}


def create(settings: dict, context):
    from .driver import SerialStand

    return SerialStand(settings["url"], baudrate=int(settings["baudrate"]),
                       telemetry_hz=float(settings["telemetry_hz"]), timeout_s=float(settings["timeout_s"]),
                       max_corrupt_lines=int(settings["max_corrupt_lines"]), time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("stand-serial", create, settings=SETTINGS,
                       description="Two-axis stand, ASCII line protocol over a serial port or any pyserial URL")
