"""The `stand_canopen` plugin's hook: two CiA 402 drives on CANopen, and their settings.

The interface is configuration: socketcan in a lab, virtual in tests; bitrate 0 leaves the
interface's own. An empty EDS is the generic CiA 402 drive's that triadcal ships."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import can_bus_settings, timeout_setting

SETTINGS = SettingsSchema.of(
    *can_bus_settings(),
    Setting("node_lambda1", 0x21, "node id of the lambda1 (outer axis) drive", minimum=1, maximum=127,
            label="Lambda1 drive node id"),
    Setting("node_lambda2", 0x22, "node id of the lambda2 (inner axis) drive", minimum=1, maximum=127,
            label="Lambda2 drive node id"),
    Setting("eds_lambda1", "", "EDS file of the lambda1 drive; empty: the generic CiA 402 drive's", "file",
            label="Lambda1 drive EDS file"),
    Setting("eds_lambda2", "", "EDS file of the lambda2 drive; empty: the generic CiA 402 drive's", "file",
            label="Lambda2 drive EDS file"),
    Setting("sync_hz", 100.0, "SYNC rate, and so the rate of the position readings", unit="Hz",
            minimum=1.0, maximum=1000.0, label="SYNC rate"),
    timeout_setting("how long a drive's heartbeat or reply may be missing before it counts as lost"))


def create(settings: dict, context):
    from triadcal.plugins.can_bus import open_bus
    from triadcal.plugins.canopen_bus import eds_path

    from .driver import EDS, CanopenStand

    def bus():
        return open_bus(settings["interface"], settings["channel"], int(settings["bitrate"]) or None,
                        device="stand-canopen")

    return CanopenStand(bus, nodes=(int(settings["node_lambda1"]), int(settings["node_lambda2"])),
                        eds=(eds_path(settings["eds_lambda1"], EDS), eds_path(settings["eds_lambda2"], EDS)),
                        sync_hz=float(settings["sync_hz"]), timeout_s=float(settings["timeout_s"]), clock=context.clock)


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("stand-canopen", create, settings=SETTINGS,
                       description="Two-axis stand of two CiA 402 drives on CANopen (canopen on python-can)")
