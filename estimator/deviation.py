"""Deviations from nominal, the units an engineer reads and requirements are set in.

Results carry K in mV/g and W0 in mV (METHOD.md section 8); deviations are
dK_i = K_i / K_nom - 1 in %, dW0_i = (W0_i - W0_nom) / K_nom in mg (section 3). Angles
(nominal 0) stay in arcmin and dR in mm. Sigmas are scales, so they convert without the offset.
"""
from __future__ import annotations

from typing import TypeVar, overload

import numpy as np

from .model import AXES
from .nominal import Nominal
from .results import unit_of

SCALE_FACTORS = ("K_x", "K_y", "K_z")
# Each converts a value, or an array of values of one parameter (an estimate track's), elementwise.
Values = TypeVar("Values", float, np.ndarray)


@overload
def deviation(name: str, value: Values, nominal: Nominal) -> Values: ...
@overload
def deviation(name: str, value: None, nominal: Nominal) -> None: ...
def deviation(name: str, value: float | np.ndarray | None, nominal: Nominal) -> float | np.ndarray | None:
    """A flat value as its deviation from nominal: dK %, dW0 mg; others unchanged."""
    if value is None:
        return None
    if name in SCALE_FACTORS:
        return (value / nominal.K[AXES.index(name[-1])] - 1.0) * 100.0
    if name.startswith("W0_"):
        i = AXES.index(name[-1])
        return (value - nominal.W0[i]) / nominal.K[i] * 1e3
    return value


@overload
def deviation_sigma(name: str, sigma: Values, nominal: Nominal) -> Values: ...
@overload
def deviation_sigma(name: str, sigma: None, nominal: Nominal) -> None: ...
def deviation_sigma(name: str, sigma: float | np.ndarray | None, nominal: Nominal) -> float | np.ndarray | None:
    """A 1-sigma in deviation units."""
    if sigma is None:
        return None
    if name in SCALE_FACTORS:
        return sigma / nominal.K[AXES.index(name[-1])] * 100.0
    if name.startswith("W0_"):
        return sigma / nominal.K[AXES.index(name[-1])] * 1e3
    return sigma


def deviation_unit(name: str) -> str:
    if name in SCALE_FACTORS:
        return "%"
    if name.startswith("W0_"):
        return "mg"
    return unit_of(name)
