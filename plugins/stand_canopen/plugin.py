"""The `stand_canopen` plugin's hook: two CiA 402 drives on CANopen, and their settings.

The interface is configuration: socketcan in a lab, virtual in tests; bitrate 0 leaves the
interface's own. An empty EDS is the generic CiA 402 drive's that triadcal ships."""
from __future__ import annotations

from triadcal.plugins import hookimpl

SETTINGS = {"interface": "socketcan", "channel": "can0", "bitrate": 0, "node_lambda1": 0x21, "node_lambda2": 0x22,
            "eds_lambda1": "", "eds_lambda2": "", "sync_hz": 100.0, "timeout_s": 1.0}


def create(settings: dict, context):
    from triadcal.plugins.stand_can.driver import open_bus

    from .driver import CanopenStand, eds_path

    def bus():
        return open_bus(settings["interface"], settings["channel"], int(settings["bitrate"]) or None,
                        device="stand-canopen")

    sync_hz = float(settings["sync_hz"])
    if not 1.0 <= sync_hz <= 1000.0:
        raise ValueError(f"sync_hz must be 1..1000 Hz, got {sync_hz:g}")
    return CanopenStand(bus, nodes=(int(settings["node_lambda1"]), int(settings["node_lambda2"])),
                        eds=(eds_path(settings["eds_lambda1"]), eds_path(settings["eds_lambda2"])),
                        sync_hz=sync_hz, timeout_s=float(settings["timeout_s"]), clock=context.clock)


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("stand-canopen", create, settings=SETTINGS,
                       description="Two-axis stand of two CiA 402 drives on CANopen (canopen on python-can)")
