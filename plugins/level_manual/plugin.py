"""The `level_manual` plugin: a LevelInput whose reading the operator types in."""
from __future__ import annotations

from triadcal.estimator.runfile import LevelCheck
from triadcal.plugins import hookimpl
from triadcal.plugins.api import DeviceContext, DeviceInfo, LevelInput

from .form import level_check

SETTINGS = {"value_arcmin": 0.0, "sigma_arcmin": 0.5}


class ManualLevel(LevelInput):
    """The reading entered in the wizard's dialog (or the text form), checked on creation."""

    def __init__(self, settings: dict, context: DeviceContext):
        self.info = DeviceInfo("level", "level_manual", model="manual entry")
        self._reading = level_check(float(settings["value_arcmin"]), float(settings["sigma_arcmin"]))

    def read_level(self) -> LevelCheck:
        return self._reading


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_level("manual", ManualLevel, settings=SETTINGS,
                       description="Level reading dpsi - dlambda2 typed in by the operator (arcmin)")
