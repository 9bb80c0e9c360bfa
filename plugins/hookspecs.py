"""The one hook a triadcal plugin implements.

A plugin is a module (or object) registered through the entry-point group
`triadcal.plugins`, the built-in ones exactly like third-party ones. It implements

    from triadcal.plugins import hookimpl

    @hookimpl
    def triadcal_register_devices(registry): ...

and calls registry.add_stand / add_module / add_level for each device it offers.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:  # the registry pulls in the device API (numpy, the estimator): not at import
    from .registry import DeviceRegistry

PROJECT = "triadcal"
ENTRY_POINT_GROUP = "triadcal.plugins"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def triadcal_register_devices(registry: DeviceRegistry) -> None:
    """Add this plugin's devices to `registry` (add_stand, add_module, add_level)."""
