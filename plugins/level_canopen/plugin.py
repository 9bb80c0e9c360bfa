"""The `level_canopen` plugin's hook: a CiA 410 inclinometer on CANopen, and its settings.

The interface is configuration: socketcan in a lab, virtual in tests; bitrate 0 leaves the
interface's own. An empty EDS is the generic CiA 410 inclinometer's that triadcal ships."""
from __future__ import annotations

from triadcal.plugins import hookimpl

SETTINGS = {"interface": "socketcan", "channel": "can0", "bitrate": 0, "node": 0x30, "eds": "",
            "axis": "lateral",  # the slope (long 0x6010 or lateral 0x6020) along the platter's y2 axis
            "sign": 1.0,  # +1 or -1: how the inclinometer is mounted
            "zero_arcmin": 0.0,  # the inclinometer's own zero offset
            "settle_s": 2.0,  # the device's seconds of samples averaged
            "rate_hz": 50.0,  # TPDO1's rate while reading
            "sigma_arcmin": 0.5,  # the instrument's accuracy (1-sigma)
            "timeout_s": 1.0}


def create(settings: dict, context):
    from triadcal.plugins.stand_can.driver import open_bus

    from .driver import CanopenLevel

    def bus():
        return open_bus(settings["interface"], settings["channel"], int(settings["bitrate"]) or None,
                        device="level-canopen")

    return CanopenLevel(bus, node=int(settings["node"]), eds=settings["eds"], axis=settings["axis"],
                        sign=settings["sign"], zero_arcmin=float(settings["zero_arcmin"]),
                        settle_s=float(settings["settle_s"]), rate_hz=float(settings["rate_hz"]),
                        sigma_arcmin=float(settings["sigma_arcmin"]), timeout_s=float(settings["timeout_s"]))


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_level("level-canopen", create, settings=SETTINGS,
                       description="CiA 410 inclinometer on CANopen (canopen on python-can)")
