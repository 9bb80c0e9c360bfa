"""What a MEMS triad's calibration can hold: the bounds every calibration is checked against when
it is read (a calibration file, a result that becomes one, a history record).

The bounds come from METHOD.md section 7 and the seed's device (ADXL325: 174 mV/g, sensitivity
156..192 mV/g over parts, i.e. +-10 %):

- misalignment: Table 3 draws the angles with a 1 deg sigma, the hardware of Table 5 has 2 deg 23'
  at most; 5 deg (300') is far beyond both. Past a few degrees the small-angle M of section 3 is
  no longer the triad's geometry, and a chip that far off its seat is not a calibrated triad;
- scale: within 0.8..1.25 of the nominal (the datasheet's +-10 % twice over; Table 3 draws 1 %,
  Table 5 is within 1.5 %);
- zero: within 2 g of the nominal zero at the nominal scale (Table 2's class is +-2 g: a zero as
  far off as the range leaves no range on one side);
- the correction's condition: diag(K/K_nom)·M within 1.5. Axes at the two ends of the datasheet
  tolerance differ by 1.23, and angles of a few degrees add a few per cent; beyond 1.5 the
  correction amplifies one axis's noise over another's by more than any real triad needs.

Where the result states no nominal (a dynamic result), the median of its three axes stands in for
it: the three accelerometers of a triad share one datasheet.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

import numpy as np

from .model import ARCMIN, AXES, MISALIGNMENT_NAMES, misalignment_matrix
from .nominal import Nominal

MAX_ANGLE_ARCMIN = 300.0
SCALE_RATIO = (0.8, 1.25)
MAX_ZERO_OFFSET_G = 2.0
MAX_CONDITION = 1.5


class ParameterValues(Protocol):
    """What is checked of a results.ParameterSet (which imports this module, so it is not named here)."""

    @property
    def K_mV_per_g(self) -> tuple[float | None, ...]: ...
    @property
    def W0_mV(self) -> tuple[float | None, ...]: ...
    @property
    def misalignment_arcmin(self) -> Mapping[str, float | None]: ...


def calibration_problem(values: ParameterValues, nominal: Nominal | None) -> str | None:
    """The first bound `values` breaks, as one line naming the parameter; None when within all."""
    problem = _first_problem(values, nominal)
    return None if problem is None else f"{problem}; not a MEMS triad's calibration (a hand-edited or damaged file?)"


def _first_problem(values: ParameterValues, nominal: Nominal | None) -> str | None:
    K = np.array([np.nan if k is None else k for k in values.K_mV_per_g])
    W0 = np.array([np.nan if w is None else w for w in values.W0_mV])
    unit = nominal.output_unit if nominal is not None else "output units"
    for axis, k in zip(AXES, K):
        if not k > 0 and not np.isnan(k):
            return f"K_{axis} = {k:g} {unit}/g: a scale factor is positive"
    if nominal is not None:
        K_ref, W0_ref, against = np.asarray(nominal.K), np.asarray(nominal.W0), "the nominal"
    else:
        K_ref = np.full(3, np.nanmedian(K)) if not np.isnan(K).all() else np.ones(3)
        W0_ref = np.full(3, np.nanmedian(W0)) if not np.isnan(W0).all() else np.zeros(3)
        against = "the median of the three axes (the file states no nominal)"
    lo, hi = SCALE_RATIO
    for axis, k, ref in zip(AXES, K, K_ref):
        if not np.isnan(k) and not lo <= k / ref <= hi:
            return (f"K_{axis} = {k:g} {unit}/g is {k / ref:.3g} times {against} {ref:g}; a MEMS triad's scale "
                    f"factor is within {lo:g}..{hi:g} of it")
    for axis, w, ref, k in zip(AXES, W0, W0_ref, K_ref):
        if not np.isnan(w) and abs(w - ref) / k > MAX_ZERO_OFFSET_G:
            return (f"W0_{axis} = {w:g} {unit} is {(w - ref) / k:.3g} g from {against} {ref:g} {unit}; a MEMS "
                    f"triad's zero is within {MAX_ZERO_OFFSET_G:g} g of it")
    for name in MISALIGNMENT_NAMES:
        angle = values.misalignment_arcmin.get(name)
        if angle is not None and abs(angle) > MAX_ANGLE_ARCMIN:
            return (f"{name} = {angle:g} arcmin: a MEMS triad's misalignment angles are within "
                    f"{MAX_ANGLE_ARCMIN:g} arcmin ({MAX_ANGLE_ARCMIN / 60:g} deg)")
    if np.isnan(K).any():
        return None
    angles = {n: (values.misalignment_arcmin.get(n) or 0.0) * ARCMIN for n in MISALIGNMENT_NAMES}
    condition = float(np.linalg.cond(np.diag(K / K_ref) @ misalignment_matrix(angles)))
    if condition > MAX_CONDITION:
        return (f"the correction matrix diag(K/K_nominal)·M has condition {condition:.3g} (scale factors "
                f"{', '.join(f'{k:g}' for k in K)}); a MEMS triad's is within {MAX_CONDITION:g}")
    return None
