"""Requirements on the stand and on the test from the triad's accuracy class (seed eqs. 6-8).

METHOD.md section 6. For a triad of accuracy class `a` (mg) and range +-n g, eq. (7)
bounds the error that levelling and angle-sensor errors of size d leave in a static
calibration by (1 + 2n) g d. The test must be finer than the class by a test accuracy
ratio (3 here, the usual metrological 1:3), so

    d <= a / (ratio (1 + 2n))      rounded down to a whole step (1 arcmin): the stand's spec.

From the stand's spec d the accuracies the test itself reaches follow:

    dW0    = g d                         (eq. 6: dW0_z = g dpsi K_z, in g units)
    dK     = dW0 / ((1 + 2n) g)          (the same (1 + 2n) g bound of eq. 7, for a scale factor)
    dalpha = d_level + d_angle           (eq. 6: d(gamma_y) = -dpsi - dlambda2)
    dR     = dW0 g / lambda'^2           (eq. 8: dW0 = lambda'^2 dR)

For the seed's case (10 mg, +-2 g, 75 deg/s) this gives 2', 2', 0.58 mg, 0.0116 %, 4' and
3.3 mm, Table 2's 2', 2', 0.6 mg, 0.012 %, 4' and 3.5 mm. Table 2's dR follows from its
rounded 0.6 mg and lambda' taken as 1.3 rad/s (75 deg/s is 1.309 rad/s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from .model import ARCMIN, DEG, G_STANDARD, MISALIGNMENT_NAMES


class RequirementStatus(StrEnum):
    """One estimate against its required accuracy, as the results step and the report show it."""

    PASS = "pass"
    FAIL = "fail"
    NO_SIGMA = "no sigma"
    NOT_OBSERVABLE = "not observable"
    NOT_REQUIRED = "-"


def requirement_status(value: float | None, sigma: float | None, required: float | None,
                       k: float) -> RequirementStatus:
    """It passes when U = k u is within the requirement (value, u, required in one unit; METHOD.md section 10)."""
    if required is None:
        return RequirementStatus.NOT_REQUIRED
    if value is None:
        return RequirementStatus.NOT_OBSERVABLE
    if sigma is None:
        return RequirementStatus.NO_SIGMA
    return RequirementStatus.PASS if k * sigma <= required else RequirementStatus.FAIL


@dataclass(frozen=True)
class StandRequirements:
    """What the stand must hold and what the test then reaches; report units."""

    accuracy_class_mg: float
    range_g: float
    peak_rate_deg_s: float
    levelling_limit_arcmin: float  # the bound before rounding down
    levelling_arcmin: float        # dpsi, dtheta: the stand's levelling spec
    angle_sensor_arcmin: float     # dlambda: the angle sensors' spec
    dW0_mg: float
    dK_percent: float
    dalpha_arcmin: float
    dR_mm: float

    def rows(self) -> list[tuple[str, float, str]]:
        """(quantity, value, unit) in the order of seed Table 2."""
        return [("stand levelling dpsi (dtheta)", self.levelling_arcmin, "arcmin"),
                ("angle sensors dlambda", self.angle_sensor_arcmin, "arcmin"),
                ("bias dW0", self.dW0_mg, "mg"),
                ("scale factor dK", self.dK_percent, "%"),
                ("misalignment dalpha", self.dalpha_arcmin, "arcmin"),
                (f"lever arm dR (at {self.peak_rate_deg_s:.3g} deg/s)", self.dR_mm, "mm")]

    def required(self, name: str) -> float | None:
        """The required test accuracy of a flat parameter in deviation units (dW0 mg, dK %, arcmin,
        mm), which U = k u must be within; None for the stand's own errors, which it does not bound.
        dR's depends on the peak rate (eq. 8): show peak_rate_deg_s beside it."""
        if name.startswith("W0_"):
            return self.dW0_mg
        if name in ("K_x", "K_y", "K_z"):
            return self.dK_percent
        if name in MISALIGNMENT_NAMES:
            return self.dalpha_arcmin
        if name.startswith("dR_"):
            return self.dR_mm
        return None


def stand_requirements(accuracy_class_mg: float = 10.0, range_g: float = 2.0, peak_rate_deg_s: float = 75.0,
                       test_ratio: float = 3.0, step_arcmin: float = 1.0, g: float = G_STANDARD) -> StandRequirements:
    """Seed eqs. 6-8 from the class, the range and the stand's peak rate (see the module's text)."""
    for name, value in (("accuracy class", accuracy_class_mg), ("range", range_g),
                        ("peak rate", peak_rate_deg_s), ("test ratio", test_ratio), ("step", step_arcmin)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive number, got {value!r}")
    spread = 1.0 + 2.0 * range_g
    limit_rad = accuracy_class_mg * 1e-3 / (test_ratio * spread)
    limit_arcmin = limit_rad / ARCMIN
    spec_arcmin = math.floor(limit_arcmin / step_arcmin + 1e-9) * step_arcmin
    if spec_arcmin <= 0:  # finer than one step: keep the exact bound rather than demand zero
        spec_arcmin = limit_arcmin
    d = spec_arcmin * ARCMIN
    dW0_g = d  # g * d in units of g
    rate = peak_rate_deg_s * DEG
    return StandRequirements(
        accuracy_class_mg=accuracy_class_mg, range_g=range_g, peak_rate_deg_s=peak_rate_deg_s,
        levelling_limit_arcmin=limit_arcmin, levelling_arcmin=spec_arcmin, angle_sensor_arcmin=spec_arcmin,
        dW0_mg=dW0_g * 1e3, dK_percent=dW0_g / spread * 100.0, dalpha_arcmin=2.0 * spec_arcmin,
        dR_mm=dW0_g * g / rate**2 * 1e3)
