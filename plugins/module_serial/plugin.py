"""The `module_serial` plugin's hook: the serial module driver and its settings."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import baudrate_setting, device_time_sync, timeout_setting, url_setting

SETTINGS = SettingsSchema.of(
    url_setting(), baudrate_setting(921600),
    Setting("sample_rate_hz", 0.0, "sample rate to ask the module for; 0 keeps the module's own",
            unit="Hz", minimum=0.0, maximum=10_000.0),
    timeout_setting(),
    Setting("max_corrupt_frames", 0, "frames with a bad CRC tolerated before the stream ends",
            minimum=0, maximum=1_000_000, label="Bad-CRC frames tolerated"))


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
