"""The fixture a lab keeps: which modules sit where on the platter (their serials and lever arms).

Each module's nominal lever arm is in frame 2 (METHOD.md section 2), in mm; a session's
sidecars carry it as R_nominal_mm. Its file is fixture_file's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Fixture:
    serials: tuple[str, ...]
    R_nominal_mm: tuple[tuple[float, float, float], ...]
    name: str = ""

    def __len__(self) -> int:
        return len(self.serials)

    def output_slices(self) -> dict[str, slice]:
        """Each triad's columns in the outputs of a module that samples them all: triad k in 3k..3k+2."""
        return {serial: slice(3 * k, 3 * k + 3) for k, serial in enumerate(self.serials)}

    @classmethod
    def evenly(cls, modules: int, R_first_mm: tuple[float, float, float]) -> Fixture:
        """`modules` modules SN-1.. evenly round the platter axis (x2) at R_first's radius and height."""
        x, y, z = R_first_mm
        radius, start = math.hypot(y, z), math.atan2(z, y)
        angles = start + 2 * np.pi * np.arange(modules) / modules
        return cls(tuple(f"SN-{k + 1}" for k in range(modules)),
                   tuple((x, radius * float(np.cos(a)), radius * float(np.sin(a))) for a in angles),
                   f"{modules} modules evenly round the platter")
