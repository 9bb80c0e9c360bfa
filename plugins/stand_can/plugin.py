"""The `stand_can` plugin's hook: the CAN stand driver and its settings.

The interface is configuration: socketcan in a lab, virtual in tests; bitrate 0 leaves
the interface's own."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import can_bus_settings, device_time_sync, timeout_setting

SETTINGS = SettingsSchema.of(
    *can_bus_settings(),
    Setting("node", 0x10, "the stand controller's node id", minimum=1, maximum=127, label="Node id"),
    Setting("telemetry_hz", 100, "rate of the angle telemetry frames", unit="Hz", minimum=1, maximum=1000,
            label="Telemetry rate"),
    timeout_setting())


def create(settings: dict, context):
    from triadcal.plugins.can_bus import open_bus

    from .driver import CanStand

    def bus():
        return open_bus(settings["interface"], settings["channel"], int(settings["bitrate"]) or None)

    return CanStand(bus, node=int(settings["node"]), telemetry_hz=int(settings["telemetry_hz"]),
                    timeout_s=float(settings["timeout_s"]), time_sync=device_time_sync(context))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("stand-can", create, settings=SETTINGS,
                       description="Two-axis stand on a CAN bus (python-can: socketcan, virtual, ...)")
