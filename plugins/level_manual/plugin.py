"""The `level_manual` plugin: a LevelInput whose reading the operator types in."""
from __future__ import annotations

from triadcal.estimator.model import LevelCheck
from triadcal.plugins import hookimpl
from triadcal.plugins.api import DeviceContext, DeviceError, DeviceInfo, LevelInput
from triadcal.plugins.settings import Setting, SettingsSchema

from .form import MAX_READING_ARCMIN, level_check

SETTINGS = SettingsSchema.of(
    Setting("value_arcmin", None, "the reading dpsi - dlambda2 at lambda1 = 90 deg, lambda2 = 0; none: not read yet",
            "float", unit="arcmin", minimum=-MAX_READING_ARCMIN, maximum=MAX_READING_ARCMIN, optional=True,
            label="Level reading"),
    Setting("sigma_arcmin", 0.5, "its 1-sigma", unit="arcmin", minimum=0.001, maximum=MAX_READING_ARCMIN,
            label="Reading 1-sigma"))


class ManualLevel(LevelInput):
    """The reading entered in the wizard's dialog (or the text form), checked on creation."""

    def __init__(self, settings: dict, context: DeviceContext):
        self.info = DeviceInfo("level", "level_manual", model="manual entry")
        value = settings["value_arcmin"]
        # Unset, it has read nothing: a reading nobody made must not pass for one (0.0 would).
        self._reading = None if value is None else level_check(float(value), float(settings["sigma_arcmin"]))

    def read_level(self) -> LevelCheck:
        if self._reading is None:
            raise DeviceError("manual level: no reading entered yet: type it in the Devices panel's Level reading, "
                              "or enter it at the extra step")
        return self._reading


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_level("manual", ManualLevel, settings=SETTINGS,
                       description="Level reading dpsi - dlambda2 typed in by the operator (arcmin)")
