"""The `example` plugin's hook: registers the example-lines module with its settings.

The entry point (pyproject.toml, group triadcal.plugins) names this module. It imports
only the hook marker; the driver and its helpers load when the app builds a device.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema

if TYPE_CHECKING:
    from triadcal.plugins.api import AccelerometerModule, DeviceContext, Settings
    from triadcal.plugins.registry import DeviceRegistry

# The schema: each setting's type, unit, range and one-line doc. The registry checks the app's
# forms, profiles and `--module-set` against it; the factory gets the checked values.
SETTINGS = SettingsSchema.of(
    Setting("url", "", "serial port or pyserial URL (COM3, /dev/ttyUSB0, socket://HOST:PORT)", "serial-port"),
    Setting("baudrate", 115200, "line speed", unit="Bd", minimum=300, maximum=4_000_000),
    Setting("timeout_s", 1.0, "how long the module may stay silent before it counts as lost", unit="s",
            minimum=0.05, maximum=60.0))


def create(settings: Settings, context: DeviceContext) -> AccelerometerModule:
    from triadcal.plugins.wire import device_time_sync

    from .driver import LineModule

    # Its own time sync, or the context's one when all devices stamp on one clock.
    return LineModule(settings["url"], baudrate=int(settings["baudrate"]), timeout_s=float(settings["timeout_s"]),
                      time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry: DeviceRegistry) -> None:
    registry.add_module("example-lines", create, settings=SETTINGS,
                        description="Example accelerometer module: one text line per sample on a serial port "
                                    "or pyserial URL")
