"""The `level_canopen` plugin's hook: a CiA 410 inclinometer on CANopen, and its settings.

The interface is configuration: socketcan in a lab, virtual in tests; bitrate 0 leaves the
interface's own. An empty EDS is the generic CiA 410 inclinometer's that triadcal ships."""
from __future__ import annotations

from triadcal.plugins import hookimpl
from triadcal.plugins.settings import Setting, SettingsSchema
from triadcal.plugins.wire import can_bus_settings, timeout_setting

from .protocol import AXES

SETTINGS = SettingsSchema.of(
    *can_bus_settings(),
    Setting("node", 0x30, "node id of the inclinometer", minimum=1, maximum=127, label="Node id"),
    Setting("eds", "", "EDS file of the inclinometer; empty: the generic CiA 410 inclinometer's", "file",
            label="EDS file"),
    Setting("axis", "lateral", "the slope (long 0x6010 or lateral 0x6020) along the platter's y2 axis",
            choices=tuple(AXES), label="Slope axis"),
    Setting("sign", 1.0, "how the inclinometer is mounted: +1 or -1", choices=(1.0, -1.0), label="Mounting sign"),
    Setting("zero_arcmin", 0.0, "the inclinometer's own zero offset", unit="arcmin", minimum=-600.0, maximum=600.0,
            label="Zero offset"),
    Setting("settle_s", 2.0, "seconds of samples averaged for one reading", unit="s", minimum=0.1, maximum=3600.0,
            label="Averaging time"),
    Setting("rate_hz", 50.0, "TPDO1's rate while reading", unit="Hz", minimum=1.0, maximum=1000.0, label="TPDO1 rate"),
    Setting("sigma_arcmin", 0.5, "the instrument's accuracy (1 sigma)", unit="arcmin", minimum=0.001,
            maximum=60.0, label="Accuracy (1 sigma)"),
    timeout_setting("how long the inclinometer's heartbeat or reply may be missing before it counts as lost"))


def create(settings: dict, context):
    from triadcal.plugins.can_bus import open_bus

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
