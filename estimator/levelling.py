"""The stand's errors as a dynamic run estimated them, to correct a static run on the same stand.

The dynamic method estimates dpsi, dtheta_c (= dtheta + dlambda1) and dlambda2, exactly
the errors that bias the static method (seed eq. 6); the static fit then takes the gravity
direction as C_H2(reading_1, reading_2 + dlambda2, dpsi, dtheta_c)^T e_xi (METHOD.md
section 2) and their covariance enters its uncertainty.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .results import CalibrationResult

STAND_NAMES = ("delta_psi", "delta_theta_c", "delta_lambda2")


class LevellingSourceError(InputError):
    """A result that cannot correct a static run; the message says why."""


@dataclass(frozen=True)
class StandCorrection:
    """(dpsi, dtheta_c, dlambda2) in arcmin and their 3x3 covariance in arcmin^2."""

    values_arcmin: tuple[float, float, float]
    covariance_arcmin2: np.ndarray
    source: str = "dynamic run"

    @classmethod
    def from_result(cls, result: CalibrationResult, source: str = "dynamic run") -> StandCorrection:
        if result.method != "dynamic":
            raise LevellingSourceError(f"{source} is a {result.method} result; the levelling comes from a dynamic one")
        flat, sigma = result.flat(), result.flat_sigma()
        values = [flat.get(n) for n in STAND_NAMES]
        if any(v is None for v in values):
            raise LevellingSourceError(f"{source}: the dynamic result did not separate dpsi, dtheta_c and dlambda2 "
                                       "(no level reading in that run?)")
        cov = result.extra.get("stand_covariance_arcmin2")
        if cov is None:  # results written before the covariance was kept: the sigmas alone
            sig = [sigma.get(n) or 0.0 for n in STAND_NAMES]
            cov = np.diag(np.square(sig))
        cov = np.asarray(cov, dtype=float)
        if cov.shape != (3, 3) or not np.all(np.isfinite(cov)):
            raise LevellingSourceError(f"{source}: 'stand_covariance_arcmin2' must be a 3x3 matrix of numbers")
        dpsi, dtheta_c, dlambda2 = (float(v) for v in values if v is not None)
        return cls((dpsi, dtheta_c, dlambda2), cov, source)
