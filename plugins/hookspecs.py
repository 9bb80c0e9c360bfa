"""The one hook a triadcal plugin implements.

A plugin is a module (or object) registered through the entry-point group
`triadcal.plugins`, the built-in ones exactly like third-party ones. It implements

    @hookimpl
    def triadcal_register_devices(registry): ...

and calls registry.add_stand / add_module / add_level for each device it offers.
"""
from __future__ import annotations

import pluggy

PROJECT = "triadcal"
ENTRY_POINT_GROUP = "triadcal.plugins"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def triadcal_register_devices(registry) -> None:
    """Add this plugin's device kinds to `registry` (a plugins.registry.DeviceRegistry)."""
