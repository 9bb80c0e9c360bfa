"""The nominal values of a module and stand: the one home of their defaults.

Deviations are reported against them, the dynamic filter linearises around them and the
simulator, the run file and the app start from them. K and W0 are in the module's output
unit (mV or counts) per g and at zero g; the lever arm R is in mm (METHOD.md section 3).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .model import G_STANDARD

Triple = tuple[float, float, float]


@dataclass(frozen=True)
class Nominal:
    """The datasheet values deviations are reported against, and the unit of the outputs."""

    K: Triple = (174.0, 174.0, 174.0)
    W0: Triple = (1500.0, 1500.0, 1500.0)
    output_unit: str = "mV"
    R_mm: Triple = (133.0, 25.0, 36.0)
    g_mps2: float = G_STANDARD

    @cached_property
    def R_m(self) -> np.ndarray:
        """The lever arm in m, as the filter's blocks use it."""
        r_m: np.ndarray = np.asarray(self.R_mm, dtype=float) / 1e3
        return r_m


DEFAULT_NOMINAL = Nominal()


def as_triple(values: Any) -> Triple:
    """Three floats from any iterable of three numbers (ValueError otherwise)."""
    x, y, z = (float(v) for v in values)
    return x, y, z
