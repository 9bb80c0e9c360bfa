"""The `level_manual` plugin: a LevelInput whose reading the operator types in."""
from __future__ import annotations

from triadcal.estimator.model import LevelCheck
from triadcal.plugins import hookimpl
from triadcal.plugins.api import DeviceContext, DeviceInfo, LevelInput
from triadcal.plugins.settings import Setting, SettingsSchema

from .form import MAX_READING_ARCMIN, level_check

SETTINGS = SettingsSchema.of(
    Setting("value_arcmin", 0.0, "the reading dpsi - dlambda2 at lambda1 = 90 deg, lambda2 = 0", unit="arcmin",
            minimum=-MAX_READING_ARCMIN, maximum=MAX_READING_ARCMIN, label="Level reading"),
    Setting("sigma_arcmin", 0.5, "its 1-sigma", unit="arcmin", minimum=0.001, maximum=MAX_READING_ARCMIN,
            label="Reading 1-sigma"))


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
