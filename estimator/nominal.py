"""The nominal values of a module and stand: the one home of their defaults.

Deviations are reported against them, the dynamic filter linearises around them and the
simulator, the run file and the app start from them. K and W0 are in the module's output
unit (mV or counts) per g and at zero g; the lever arm R is in mm (METHOD.md section 3).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from .model import G_STANDARD

if TYPE_CHECKING:
    from .results import CalibrationResult
    from .runfile import RunMeta

Triple = tuple[float, float, float]


@dataclass(frozen=True)
class Nominal:
    """The datasheet values deviations are reported against, and the unit of the outputs."""

    K: Triple = (174.0, 174.0, 174.0)
    W0: Triple = (1500.0, 1500.0, 1500.0)
    output_unit: str = "mV"
    R_mm: Triple = (133.0, 25.0, 36.0)
    g_mps2: float = G_STANDARD

    @classmethod
    def from_meta(cls, meta: RunMeta) -> Nominal:
        return cls(as_triple(meta.K_nominal_mV_per_g), as_triple(meta.W0_nominal_mV), meta.output_unit,
                   as_triple(meta.R_nominal_mm), float(meta.g_mps2))

    @classmethod
    def from_result(cls, result: CalibrationResult) -> Nominal | None:
        doc = result.extra.get("nominal")
        if not isinstance(doc, dict):
            return None
        try:
            return cls(as_triple(doc["K"]), as_triple(doc["W0"]), str(result.extra.get("output_unit", "mV")))
        except (KeyError, TypeError, ValueError):
            return None

    def to_extra(self) -> dict[str, Any]:
        """What a result carries so that its tables can show deviations later."""
        return {"nominal": {"K": list(self.K), "W0": list(self.W0)}, "output_unit": self.output_unit}

    @cached_property
    def R_m(self) -> np.ndarray:
        """The lever arm in m, as the filter's blocks use it."""
        return np.asarray(self.R_mm, dtype=float) / 1e3


DEFAULT_NOMINAL = Nominal()


def as_triple(values: Any) -> Triple:
    """Three floats from any iterable of three numbers (ValueError otherwise)."""
    x, y, z = (float(v) for v in values)
    return x, y, z
