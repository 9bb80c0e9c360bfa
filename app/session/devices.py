"""The devices of one session, opened from the registry by a profile's choices (Qt-free):
the GUI's and `triadcal record`'s one way to open and close them."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from triadcal.plugins.api import AccelerometerModule, DeviceContext, LevelInput, ManualClock, MonotonicClock, Stand
from triadcal.plugins.registry import DeviceRegistry

from .profile import DeviceChoice


@dataclass
class ConnectedDevices:
    stand: Stand
    module: AccelerometerModule
    level: LevelInput | None  # a session may run without a level device
    context: DeviceContext
    choices: dict[str, DeviceChoice] = field(default_factory=dict)

    @classmethod
    def open(cls, registry: DeviceRegistry, choices: dict[str, DeviceChoice], *, instant: bool = False,
             seed: int | None = None, several_triads: bool = False) -> ConnectedDevices:
        """Create and open the stand and module, create the level (if chosen). Instant mode runs
        the simulated devices on a manual clock that moves as fast as they are read. A module
        serving several triads is refused unless `several_triads` (the caller records a session).
        Raises KeyError for an unknown device, ValueError or DeviceError for bad settings or a
        failed open."""
        clock = ManualClock() if instant else MonotonicClock()
        context = DeviceContext(clock=clock, rng=np.random.default_rng(seed), instant=instant)
        made = {kind: registry.get(kind, choice.device).create(context, **choice.settings)
                for kind, choice in choices.items()}
        stand, module = made["stand"], made["module"]
        if module.fixture is not None and not several_triads:
            raise ValueError(f"module '{choices['module'].device}' samples {len(module.fixture)} triads "
                             f"({', '.join(module.fixture.serials)}); a run here calibrates one: record the "
                             f"session with `triadcal record --export DIR`, then open DIR as a session folder")
        stand.open()
        try:
            module.open()
        except Exception:
            stand.close()
            raise
        return cls(stand, module, made.get("level"), context, dict(choices))

    def close(self) -> None:
        """Stop and close both streams; safe after a fault."""
        for action in (self.stand.stop, self.module.stop, self.module.close, self.stand.close):
            try:
                action()
            except Exception:  # closing must reach every device, whatever one of them says
                pass

    def describe(self) -> str:
        return ", ".join(f"{kind}: {choice.device}" for kind, choice in self.choices.items())
