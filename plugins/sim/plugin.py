"""The `sim` plugin's hook: registers the simulated stand, module and level."""
from __future__ import annotations

from triadcal.plugins import hookimpl

from .devices import LEVEL_SETTINGS, MODULE_SETTINGS, STAND_SETTINGS, SimLevel, SimModule, SimStand


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("sim", SimStand, settings=STAND_SETTINGS,
                       description="Simulated two-axis stand (virtual rig with known truth)")
    registry.add_module("sim", SimModule, settings=MODULE_SETTINGS,
                        description="Simulated accelerometer triad on the simulated stand")
    registry.add_level("sim", SimLevel, settings=LEVEL_SETTINGS,
                       description="Simulated level reading of the extra step")
