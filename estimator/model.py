"""The physics of METHOD.md sections 2 to 4, vectorised over samples.

Units inside the estimator are SI and radians: angles in rad, lengths in m, time in s,
specific force in g, outputs in mV. Conversion to arcmin, mm and mg happens only at
the edges (results and files).

Every function takes scalars or arrays of shape (n,) for angles and returns arrays of
shape (n, 3) or (n, 3, 3); a scalar input gives shape (3,) or (3, 3).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

G_STANDARD = 9.80665
ARCMIN = np.pi / (180.0 * 60.0)
ARCSEC = ARCMIN / 60.0
DEG = np.pi / 180.0

AXES = "xyz"   # the triad's axes, in the order of every per-axis tuple and flat name (K_x, W0_y, dR_z)
MISALIGNMENT_NAMES = ("alpha_x", "alpha_y", "beta_x", "beta_z", "gamma_y", "gamma_z")
NONLINEARITY_NAMES = tuple(f"K_{a}{b}" for a in AXES for b in AXES)   # row-major K_xx, K_xy, ..., K_zz


def _rotation(angle: ArrayLike, build: Callable[..., list[list[np.ndarray]]]) -> npt.NDArray[np.float64]:
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    rows = build(c, s, one, zero)
    return np.moveaxis(np.array(rows, dtype=float), (0, 1), (-2, -1))


def rot_x(a: ArrayLike) -> npt.NDArray[np.float64]:
    """Rx(a): maps the rotated frame's coordinates into its parent's."""
    return _rotation(a, lambda c, s, one, zero: [[one, zero, zero], [zero, c, -s], [zero, s, c]])


def rot_y(a: ArrayLike) -> npt.NDArray[np.float64]:
    return _rotation(a, lambda c, s, one, zero: [[c, zero, s], [zero, one, zero], [-s, zero, c]])


def rot_z(a: ArrayLike) -> npt.NDArray[np.float64]:
    return _rotation(a, lambda c, s, one, zero: [[c, -s, zero], [s, c, zero], [zero, zero, one]])


def c_h2(lambda1: ArrayLike, lambda2: ArrayLike, dpsi: ArrayLike = 0.0, dtheta: ArrayLike = 0.0) -> np.ndarray:
    """C_H2 = Rz(dpsi) Ry(dtheta) Ry(lambda1) Rx(lambda2), from true angles.

    Ry(dtheta) Ry(lambda1) = Ry(dtheta + lambda1): this is why dtheta and the outer
    sensor's offset dlambda1 can only be estimated as their sum dtheta_c.
    """
    return rot_z(dpsi) @ rot_y(np.asarray(dtheta) + np.asarray(lambda1)) @ rot_x(lambda2)


def platter_rate(lambda2: ArrayLike, rate1: ArrayLike, rate2: ArrayLike) -> np.ndarray:
    """Angular rate of the platter in frame 2: (l2', cos(l2) l1', -sin(l2) l1')."""
    l2, r1, r2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (lambda2, rate1, rate2)))
    return np.stack([r2, np.cos(l2) * r1, -np.sin(l2) * r1], axis=-1)


def platter_acceleration(lambda2: ArrayLike, rate1: ArrayLike, rate2: ArrayLike, acc1: ArrayLike,
                         acc2: ArrayLike) -> np.ndarray:
    """Angular acceleration of the platter in frame 2 (METHOD.md section 4)."""
    l2, r1, r2, a1, a2 = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (lambda2, rate1, rate2, acc1, acc2)))
    c, s = np.cos(l2), np.sin(l2)
    return np.stack([a2, c * a1 - s * r1 * r2, -s * a1 - c * r1 * r2], axis=-1)


def gravity_in_platter(lambda1: ArrayLike, lambda2: ArrayLike, dpsi: ArrayLike = 0.0,
                       dtheta: ArrayLike = 0.0) -> npt.NDArray[np.float64]:
    """C_H2^T e_xi: the up direction in frame 2, i.e. the specific force at rest in g."""
    return np.swapaxes(c_h2(lambda1, lambda2, dpsi, dtheta), -1, -2)[..., :, 0]


def kinematic_acceleration(lever_arm_m: ArrayLike, w: np.ndarray, wdot: np.ndarray) -> npt.NDArray[np.float64]:
    """w x (w x R) + w' x R in frame 2, m/s^2, for the lever arm R fixed in frame 2."""
    r = np.broadcast_to(np.asarray(lever_arm_m, dtype=float), np.shape(w))
    return np.cross(w, np.cross(w, r)) + np.cross(wdot, r)


def specific_force(lambda1: ArrayLike, lambda2: ArrayLike, rate1: ArrayLike, rate2: ArrayLike, acc1: ArrayLike,
                   acc2: ArrayLike, lever_arm_m: ArrayLike, dpsi: ArrayLike = 0.0, dtheta: ArrayLike = 0.0,
                   g: float = G_STANDARD) -> np.ndarray:
    """Specific force at the triad in frame 2, in g (METHOD.md section 4).

    Angles, rates and accelerations are the true ones; lever_arm_m is the true R.
    """
    w = platter_rate(lambda2, rate1, rate2)
    wdot = platter_acceleration(lambda2, rate1, rate2, acc1, acc2)
    return kinematic_acceleration(lever_arm_m, w, wdot) / g + gravity_in_platter(lambda1, lambda2, dpsi, dtheta)


@dataclass(frozen=True)
class TriadParams:
    """The sensor model of METHOD.md section 3. Angles in rad, K in mV/g, W0 in mV."""

    K: np.ndarray
    W0: np.ndarray
    alpha_x: float = 0.0
    alpha_y: float = 0.0
    beta_x: float = 0.0
    beta_z: float = 0.0
    gamma_y: float = 0.0
    gamma_z: float = 0.0
    nonlinearity: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", np.asarray(self.K, dtype=float).reshape(3))
        object.__setattr__(self, "W0", np.asarray(self.W0, dtype=float).reshape(3))
        object.__setattr__(self, "nonlinearity", np.asarray(self.nonlinearity, dtype=float).reshape(3, 3))

    @property
    def M(self) -> npt.NDArray[np.float64]:
        return misalignment_matrix(self.misalignment())

    def misalignment(self) -> dict[str, float]:
        return {name: float(getattr(self, name)) for name in MISALIGNMENT_NAMES}

    def with_misalignment(self, angles: dict[str, float]) -> TriadParams:
        changes: dict[str, Any] = {k: float(v) for k, v in angles.items()}
        return replace(self, **changes)


def misalignment_matrix(angles: dict[str, float]) -> npt.NDArray[np.float64]:
    """M of seed eq. 1: row i is the sensitive axis of accelerometer i."""
    a = {name: float(angles.get(name, 0.0)) for name in MISALIGNMENT_NAMES}
    return np.array([
        [1.0, -a["alpha_y"], a["beta_z"]],
        [a["alpha_x"], 1.0, -a["gamma_z"]],
        [-a["beta_x"], a["gamma_y"], 1.0],
    ])


def sensor_output(f_g: ArrayLike, params: TriadParams, noise_mV: ArrayLike | None = None) -> np.ndarray:
    """W = diag(K) (M f + n(f)) + W0 + noise, with n_i(f) = f_i (K_i . f). f in g, W in mV."""
    f: npt.NDArray[np.float64] = np.asarray(f_g, dtype=float)
    nonlinear = f * (f @ params.nonlinearity.T)
    w: np.ndarray = (f @ params.M.T + nonlinear) * params.K + params.W0
    if noise_mV is not None:
        w = w + noise_mV
    return w


@dataclass(frozen=True)
class StandErrors:
    """Levelling errors of the base and offsets of the angle sensors, all in rad."""

    dpsi: float = 0.0
    dtheta: float = 0.0
    dlambda1: float = 0.0
    dlambda2: float = 0.0

    @property
    def dtheta_c(self) -> float:
        return self.dtheta + self.dlambda1

    @property
    def level_check(self) -> float:
        """What the extra step measures: dpsi - dlambda2."""
        return self.dpsi - self.dlambda2


@dataclass(frozen=True)
class LevelCheck:
    """The extra step's measurement z = dpsi - dlambda2 and its 1-sigma, in arcmin."""

    delta_psi_minus_delta_lambda2_arcmin: float
    sigma_arcmin: float = 0.5

    def to_json(self) -> dict[str, Any]:
        return {"delta_psi_minus_delta_lambda2_arcmin": self.delta_psi_minus_delta_lambda2_arcmin,
                "sigma_arcmin": self.sigma_arcmin}
