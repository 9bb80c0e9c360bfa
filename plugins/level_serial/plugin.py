"""The `level_serial` plugin's hook."""
from __future__ import annotations

from triadcal.plugins import hookimpl

from .driver import SETTINGS, SerialLevel


@hookimpl
def triadcal_register_devices(registry) -> None:
    registry.add_level("serial-inclinometer", SerialLevel, settings=SETTINGS,
                       description="Digital inclinometer on a serial link (docs/protocols/level-serial.md)")
