"""The `module_serial` plugin's hook: the serial module driver and its settings."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.wire import device_time_sync

# sample_rate_hz 0 keeps the module's own rate.
SETTINGS = {"url": "", "baudrate": 921600, "sample_rate_hz": 0.0, "timeout_s": 1.0, "max_corrupt_frames": 0}


def create(settings: dict, context):
    from .driver import SerialModule

    return SerialModule(settings["url"], baudrate=int(settings["baudrate"]),
                        sample_rate_hz=float(settings["sample_rate_hz"]) or None,
                        timeout_s=float(settings["timeout_s"]), max_corrupt_frames=int(settings["max_corrupt_frames"]),
                        time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_module("module-serial", create, settings=SETTINGS,
                        description="Accelerometer module: binary frames with CRC-16 on a serial port or pyserial URL")
