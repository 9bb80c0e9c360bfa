"""The `example` plugin's hook: registers the example-lines module with its settings.

The entry point (pyproject.toml, group triadcal.plugins) names this module. It imports
only the hook marker; the driver and its helpers load when the app builds a device.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from triadcal.plugins import hookimpl

if TYPE_CHECKING:
    from triadcal.plugins.api import AccelerometerModule, DeviceContext, Settings
    from triadcal.plugins.registry import DeviceRegistry

# The defaults are the schema: the app's forms and profiles override them by name.
SETTINGS: Settings = {"url": "", "baudrate": 115200, "timeout_s": 1.0}


def create(settings: Settings, context: DeviceContext) -> AccelerometerModule:
    from triadcal.plugins.wire import device_time_sync

    from .driver import LineModule

    # One DeviceTimeSync per context: this module's clock lands on the same time base as the stand's.
    return LineModule(settings["url"], baudrate=int(settings["baudrate"]), timeout_s=float(settings["timeout_s"]),
                      time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry: DeviceRegistry) -> None:
    registry.add_module("example-lines", create, settings=SETTINGS,
                        description="Example accelerometer module: one text line per sample on a serial port "
                                    "or pyserial URL")
