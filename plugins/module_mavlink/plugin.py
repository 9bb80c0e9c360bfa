"""The `module_mavlink` plugin's hook: a flight controller's IMU over MAVLink, and its settings."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import baudrate_setting, timeout_setting

from .protocol import IMU_MESSAGES

SETTINGS = SettingsSchema.of(
    Setting("url", "", "a serial port, udpin:HOST:PORT (the vehicle sends there), udpout:HOST:PORT or "
            "tcp:HOST:PORT", "serial-port", label="Port or URL"),
    baudrate_setting(115200),
    Setting("message", "auto", "the IMU message: auto (HIGHRES_IMU, else SCALED_IMU, else RAW_IMU) or one of them",
            choices=("auto", *IMU_MESSAGES), label="IMU message"),
    Setting("rate_hz", 200.0, "the rate requested with MAV_CMD_SET_MESSAGE_INTERVAL", unit="Hz", minimum=1.0,
            maximum=10_000.0, label="Requested rate"),
    Setting("raw_per_g", 4096.0, "RAW_IMU's nominal scale (the vehicle's sensor's counts per g)", unit="counts/g",
            minimum=1.0, maximum=1e7, label="RAW_IMU scale"),
    timeout_setting(),
    Setting("max_bad_messages", 10, "garbage or CRC errors tolerated before the stream ends", minimum=0,
            maximum=1_000_000, label="Bad messages tolerated"))


def create(settings: dict, context):
    from triadcal.plugins.wire import device_time_sync

    from .driver import MavlinkModule

    return MavlinkModule(settings["url"], baudrate=int(settings["baudrate"]), message=settings["message"],
                         rate_hz=float(settings["rate_hz"]), raw_per_g=float(settings["raw_per_g"]),
                         timeout_s=float(settings["timeout_s"]), max_bad_messages=int(settings["max_bad_messages"]),
                         time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_module("mavlink", create, settings=SETTINGS,
                        description="Flight controller's IMU over MAVLink (pymavlink): serial, UDP or TCP")
