"""The `replay` plugin's hook: a stand, module and level that play back one run file."""
from __future__ import annotations

from triadcal.plugins import hookimpl

from .devices import SETTINGS, ReplayLevel, ReplayModule, ReplayStand


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_stand("replay", ReplayStand, settings=SETTINGS,
                       description="Plays the angle readings of a recorded run (run.csv + run.json)")
    registry.add_module("replay", ReplayModule, settings=SETTINGS,
                        description="Plays the outputs of a recorded run")
    registry.add_level("replay", ReplayLevel, settings=SETTINGS,
                       description="The level reading stored with a recorded run")
