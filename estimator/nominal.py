"""The nominal values of a module and stand: the one home of their defaults.

Deviations are reported against them, the dynamic filter linearises around them and the
simulator, the run file and the app start from them. K and W0 are in the module's output
unit (mV or counts) per g and at zero g; the lever arm R is in mm (METHOD.md section 3).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .errors import InputError
from .model import AXES, G_STANDARD

Triple = tuple[float, float, float]

# The zero-g output may sit far from zero output (1500 mV at 174 mV/g is 8.6 g of the scale; an
# ADXL377's 1.5 V at 6.5 mV/g is 230 g), but not 10^4 g: beyond that the nominal is no sensor's.
MAX_ZERO_G = 1e4


class NominalError(InputError):
    """A nominal K or W0 no sensor has; `field` ("K" or "W0") lets the caller name its option or key."""

    def __init__(self, message: str, field: str) -> None:
        super().__init__(message)
        self.field = field


def nominal_problem(K: Any, W0: Any, unit: str = "mV") -> NominalError | None:
    """Why (K, W0) cannot be a datasheet's nominal, or None: K positive and finite, W0 finite and
    within MAX_ZERO_G of zero output at that scale."""
    for axis, k in zip(AXES, K):
        if not (math.isfinite(k) and k > 0):
            return NominalError(f"nominal K_{axis} = {k:g} {unit}/g: a scale factor must be a positive finite "
                                "number (the datasheet's sensitivity)", "K")
    for axis, k, w in zip(AXES, K, W0):
        if not (math.isfinite(w) and abs(w) <= MAX_ZERO_G * k):
            return NominalError(f"nominal W0_{axis} = {w:g} {unit}: a zero-g output is finite and within "
                                f"{MAX_ZERO_G:g} g of zero at the scale {k:g} {unit}/g", "W0")
    return None


@dataclass(frozen=True)
class Nominal:
    """The datasheet values deviations are reported against, and the unit of the outputs."""

    K: Triple = (174.0, 174.0, 174.0)
    W0: Triple = (1500.0, 1500.0, 1500.0)
    output_unit: str = "mV"
    R_mm: Triple = (133.0, 25.0, 36.0)
    g_mps2: float = G_STANDARD

    def __post_init__(self) -> None:
        problem = nominal_problem(self.K, self.W0, self.output_unit)
        if problem is not None:
            raise problem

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
