"""The gyro triad's physics (METHOD.md section 11): the reference rate from the angle sensors,
Earth's rate in the instrument frame, and the gyro model.

Rates are in deg/s, angles from the stand in rad (as estimator/model.py takes them), the
misalignment angles in arcmin (as results state them), the specific force in g.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike
from scipy.signal import savgol_filter

from ..errors import InputError
from ..model import ARCMIN, MISALIGNMENT_NAMES, c_h2, misalignment_matrix, platter_rate

EARTH_RATE_DPS = float(np.degrees(7.2921150e-5))   # 0.0041780745 deg/s, sidereal
DEFAULT_WINDOW_S = 0.05      # the derivative's window: short against any stand motion, long against 1 kHz noise
POLYORDER = 3                # a cubic per window: a harmonic law's rate to 1e-7 of its peak at 0.05 s


@dataclass(frozen=True)
class Site:
    """Where the stand stands: the latitude and the azimuth of its zeta axis (from north, towards east)."""

    latitude_deg: float
    zeta_azimuth_deg: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.latitude_deg) and -90.0 <= self.latitude_deg <= 90.0):
            raise InputError(f"site.latitude_deg = {self.latitude_deg} is not within -90..90 degrees")
        if not np.isfinite(self.zeta_azimuth_deg):
            raise InputError(f"site.zeta_azimuth_deg = {self.zeta_azimuth_deg} is not a finite angle")

    def to_json(self) -> dict[str, float]:
        return {"latitude_deg": self.latitude_deg, "zeta_azimuth_deg": self.zeta_azimuth_deg}

    def earth_rate_horizon(self) -> npt.NDArray[np.float64]:
        """Earth's rate in the horizon frame H (xi up, zeta at the azimuth, eta = zeta x xi), deg/s.

        Earth's rate is Omega (cos(lat) north + sin(lat) up); with zeta = cos(A) north + sin(A) east,
        eta = cos(A) east - sin(A) north.
        """
        lat, az = np.radians(self.latitude_deg), np.radians(self.zeta_azimuth_deg)
        rate: npt.NDArray[np.float64] = EARTH_RATE_DPS * np.array(
            [np.sin(lat), -np.cos(lat) * np.sin(az), np.cos(lat) * np.cos(az)])
        return rate


def _derivative_per_sample(values: np.ndarray, window: int) -> np.ndarray:
    derivative: np.ndarray = savgol_filter(values, window, POLYORDER, deriv=1, axis=0, mode="interp")
    return derivative


def _window_samples(t: np.ndarray, window_s: float) -> int:
    step = float(np.median(np.diff(t)))
    window = max(POLYORDER + 2, int(round(window_s / step)) | 1)
    if window > len(t):
        raise InputError(f"the run holds {len(t)} samples: too few to differentiate the angles over "
                         f"{window_s:g} s ({window} samples)")
    return window


def angle_rates(t: ArrayLike, angles_rad: ArrayLike, window_s: float = DEFAULT_WINDOW_S) -> np.ndarray:
    """d(lambda1)/dt and d(lambda2)/dt, rad/s, shape (n, 2): a cubic Savitzky-Golay derivative.

    Taken per sample index and divided by dt/di the same way, so stamps that are not evenly spaced
    (a drifting clock, a jittering link) still give the rate per second. Readings that wrap at
    +-180 deg are unwrapped first: a rate table turns through whole revolutions.
    """
    times = np.asarray(t, dtype=float)
    angles = np.unwrap(np.asarray(angles_rad, dtype=float), axis=0)
    if times.ndim != 1 or angles.shape != (len(times), 2):
        raise InputError(f"the angles have shape {angles.shape}; expected ({len(times)}, 2) beside the times")
    if len(times) < 2 or np.any(np.diff(times) <= 0):
        raise InputError("the run's times must increase from sample to sample to differentiate the angles")
    window = _window_samples(times, window_s)
    dt_di = _derivative_per_sample(times, window)
    rates: np.ndarray = _derivative_per_sample(angles, window) / dt_di[:, None]
    return rates


def reference_rate(t: ArrayLike, angles_rad: ArrayLike, window_s: float = DEFAULT_WINDOW_S) -> np.ndarray:
    """omega_2 of METHOD.md section 11: the platter's rate relative to the base, instrument frame, deg/s (n, 3).

    The angles are the readings: a constant sensor offset changes no rate, only the projection
    through cos/sin(lambda2), which the gyro budget carries as the angle sensors' zero.
    """
    angles = np.asarray(angles_rad, dtype=float)
    rates = angle_rates(t, angles, window_s)
    omega: np.ndarray = np.degrees(platter_rate(angles[:, 1], rates[:, 0], rates[:, 1]))
    return omega


def earth_rate_dps(site: Site | None, lambda1_rad: ArrayLike, lambda2_rad: ArrayLike, dpsi: float = 0.0,
                   dtheta: float = 0.0) -> np.ndarray:
    """Earth's rate in the instrument frame, deg/s, (n, 3) (or (3,) for scalar angles): C_H2^T omega_E^H.

    No site: zero (the method's budget then carries Earth's rate as a bias error).
    """
    c = c_h2(lambda1_rad, lambda2_rad, dpsi, dtheta)
    if site is None:
        zeros: np.ndarray = np.zeros(np.shape(c)[:-1])
        return zeros
    rate: np.ndarray = np.swapaxes(c, -1, -2) @ site.earth_rate_horizon()
    return rate


@dataclass(frozen=True)
class GyroParams:
    """The gyro model of METHOD.md section 11.

    Kg in output units per deg/s, B in output units, the misalignment angles of Mg in arcmin
    (the names of estimator/model.py's M), Gs in (deg/s)/g or None (not modelled).
    """

    Kg: np.ndarray
    B: np.ndarray
    angles_arcmin: dict[str, float] = field(default_factory=lambda: dict.fromkeys(MISALIGNMENT_NAMES, 0.0))
    Gs: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "Kg", np.asarray(self.Kg, dtype=float).reshape(3))
        object.__setattr__(self, "B", np.asarray(self.B, dtype=float).reshape(3))
        unknown = set(self.angles_arcmin) - set(MISALIGNMENT_NAMES)
        if unknown:
            raise InputError(f"gyro angles {sorted(unknown)} are not among {', '.join(MISALIGNMENT_NAMES)}")
        object.__setattr__(self, "angles_arcmin",
                           {name: float(self.angles_arcmin.get(name, 0.0)) for name in MISALIGNMENT_NAMES})
        if self.Gs is not None:
            object.__setattr__(self, "Gs", np.asarray(self.Gs, dtype=float).reshape(3, 3))

    @property
    def Mg(self) -> npt.NDArray[np.float64]:
        return misalignment_matrix({name: value * ARCMIN for name, value in self.angles_arcmin.items()})

    def to_json(self) -> dict[str, Any]:
        return {"Kg": self.Kg.tolist(), "B": self.B.tolist(), "misalignment_arcmin": dict(self.angles_arcmin),
                "g_sensitivity_dps_per_g": None if self.Gs is None else self.Gs.tolist()}


def gyro_outputs(params: GyroParams, omega_dps: ArrayLike, f_g: ArrayLike) -> np.ndarray:
    """G_out = diag(Kg) (Mg omega + Gs f) + B, noise-free; omega the whole rate (omega_2 + omega_E), deg/s."""
    omega = np.asarray(omega_dps, dtype=float)
    sensed = omega @ params.Mg.T
    if params.Gs is not None:
        sensed = sensed + np.asarray(f_g, dtype=float) @ params.Gs.T
    out: np.ndarray = sensed * params.Kg + params.B
    return out
