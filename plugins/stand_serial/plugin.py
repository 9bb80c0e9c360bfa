"""The `stand_serial` plugin's hook: the serial stand driver and its settings."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import baudrate_setting, device_time_sync, timeout_setting, url_setting

SETTINGS = SettingsSchema.of(
    url_setting(), baudrate_setting(115200),
    Setting("telemetry_hz", 100.0, "rate of the stand's angle telemetry", unit="Hz", minimum=1.0, maximum=1000.0,
            label="Telemetry rate"),
    timeout_setting(),
    Setting("max_corrupt_lines", 0, "corrupt telemetry lines tolerated before the stream ends",
            minimum=0, maximum=1_000_000, label="Corrupt lines tolerated"))


def create(settings: dict, context):
    from .driver import SerialStand

    return SerialStand(settings["url"], baudrate=int(settings["baudrate"]),
                       telemetry_hz=float(settings["telemetry_hz"]), timeout_s=float(settings["timeout_s"]),
                       max_corrupt_lines=int(settings["max_corrupt_lines"]), time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("stand-serial", create, settings=SETTINGS,
                       description="Two-axis stand, ASCII line protocol over a serial port or any pyserial URL")
