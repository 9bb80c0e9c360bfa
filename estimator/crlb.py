"""The Cramér–Rao bound of a planned run: how well any unbiased estimator can do.

Output-error model with white noise (METHOD.md sections 3 and 4): the outputs are
W(t; theta) = diag(K) (M f + n(f)) + W0 + noise, where f is the specific force at the
triad computed from the angle readings plus the offsets (ideal angle sensors) and the
true lever arm. The parameters are

    theta = (K(3), W0(3), alpha_x..gamma_z, [K_ij(9)], dpsi, dtheta_c, dlambda2, dR(3))

in the order of `ParameterSet.flat()`, then the two clocks' offset and drift (METHOD.md
section 9): the outputs of row t belong to the readings at t + L, L = o - d t, so

    dW/do = dW/dt (along the motion),   dW/dd = -t dW/dt + 2 dW/df f_kin

(the drift's second term: in the module's seconds the rates are (1 - d) times the true
ones, which scales the kinematic force f_kin by (1 - d)^2). With the noise covariance Sigma = diag(sigma_i^2)
(sigma_i = noise in mg times K_i), the Fisher information is

    J = sum_t G_t^T Sigma^-1 G_t  (+ h h^T / sigma_z^2 for the level reading z = dpsi - dlambda2)

with G_t = dW(t)/dtheta evaluated analytically at the configuration's truth. The
bound of parameter i is sqrt((J^+)_ii) when e_i lies in the range of J; a parameter with
a component along a null direction of J is not observable and gets None.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import cast

import numpy as np
import numpy.typing as npt

from .deviation import deviation_sigma, deviation_unit
from .model import (
    ARCMIN,
    AXES,
    MISALIGNMENT_NAMES,
    NONLINEARITY_NAMES,
    StandErrors,
    gravity_in_platter,
    kinematic_acceleration,
    platter_acceleration,
    platter_rate,
    rot_x,
    rot_y,
    rot_z,
    sensor_output,
)
from .nominal import Nominal, Triple
from .results import unit_of
from .simulate import SimulationConfig, VirtualRig

STAND_NAMES = ("delta_psi", "delta_theta_c", "delta_lambda2")
# Report unit per SI unit of each parameter kind (rad -> arcmin, m -> mm).
_REPORT_SCALE = {"arcmin": 1.0 / ARCMIN, "mm": 1e3, "mV/g": 1.0, "mV": 1.0, "1/g": 1.0, "ms": 1e3, "ppm": 1e6}
TIMING_NAMES = ("offset_ms", "drift_ppm")
# Half-step of the central difference for dW/dt, s: its error (h w)^2 / 6 is ~1e-8 relative.
_TIME_STEP = 1e-4

# Null directions of the normalised Fisher matrix: eigenvalues below this fraction of
# the largest one. Exact degeneracies (dlambda2 vs gamma_y, gamma_z without the level
# reading) come out at ~1e-16; weak but real information lies many decades above.
_NULL_EIGENVALUE = 1e-11
# A parameter is unobservable when this share of a null direction (squared component
# of the normalised eigenvector) is its own. The null direction without the level
# reading is dlambda2 = gamma_y = gamma_z (shares 0.5, 0.33, 0.17) with second-order
# traces (< 1e-4) of K_y, dR_y... through the truth's own misalignments: those stay
# observable, bounded with the unobservable ones held fixed, as a result reports them.
_NULL_SHARE = 1e-3
# Samples per block when summing the Fisher matrix (bounds memory for long runs).
_BLOCK = 20000


def parameter_names(include_nonlinearity: bool = False, include_timing: bool = True) -> tuple[str, ...]:
    names = [f"K_{a}" for a in AXES] + [f"W0_{a}" for a in AXES] + list(MISALIGNMENT_NAMES)
    if include_nonlinearity:
        names += NONLINEARITY_NAMES
    names += list(STAND_NAMES) + [f"dR_{a}" for a in AXES]
    return tuple(names + list(TIMING_NAMES) if include_timing else names)


@dataclass(frozen=True)
class CramerRaoBound:
    """1-sigma bounds in report units; None where the plan cannot observe a parameter."""

    names: tuple[str, ...]
    sigma: dict[str, float | None]
    fisher: np.ndarray  # (p, p) in SI units, indexed like `names`
    unobservable: list[str]
    K_nominal: tuple[float, float, float]
    duration_s: float
    samples: int

    def deviation_sigma(self, name: str) -> float | None:
        """The bound in the units requirements use: mg for W0, % for K, else report units."""
        return deviation_sigma(name, self.sigma[name], Nominal(K=self.K_nominal))

    deviation_unit = staticmethod(deviation_unit)


def output_jacobian(config: SimulationConfig, t: np.ndarray, include_nonlinearity: bool = False,
                    include_timing: bool = True) -> np.ndarray:
    """dW/dtheta at times t: shape (n, 3, p) in SI units (offset s, drift 1), columns in `parameter_names` order."""
    truth = config.truth
    triad, stand = truth.triad, truth.stand
    motion = config.trajectory.evaluate(t)
    l1 = motion.angle[:, 0] + stand.dlambda1
    l2 = motion.angle[:, 1] + stand.dlambda2
    r1, r2 = motion.rate[:, 0], motion.rate[:, 1]
    a1, a2 = motion.acc[:, 0], motion.acc[:, 1]
    R = config.lever_arm_m
    g = config.g

    w = platter_rate(l2, r1, r2)
    wdot = platter_acceleration(l2, r1, r2, a1, a2)
    up = gravity_in_platter(l1, l2, stand.dpsi, stand.dtheta)
    f = kinematic_acceleration(R, w, wdot) / g + up

    # Stand parameters: each is a small rotation about one frame axis at one level of
    # C_H2 = Rz(dpsi) Ry(dtheta_c + l1) Rx(l2); d(Q(a)^T v)/da = (Q^T v) x e for Q about e.
    ex, ey, ez = np.eye(3)
    outer_T = np.swapaxes(rot_y(motion.angle[:, 0] + stand.dtheta_c), -1, -2)
    platter_T = np.swapaxes(rot_x(l2), -1, -2)
    up_in_s = rot_z(stand.dpsi).T @ ex
    up_in_1 = outer_T @ up_in_s
    d_up_psi = np.einsum("nij,nj->ni", platter_T, outer_T @ np.cross(up_in_s, ez))
    d_up_theta = np.einsum("nij,nj->ni", platter_T, np.cross(up_in_1, ey))
    d_up_lambda2 = np.cross(up, ex)
    # lambda2 also turns the platter's rate and acceleration (R is fixed in frame 2).
    c, s = np.cos(l2), np.sin(l2)
    zero = np.zeros_like(l2)
    dw = np.stack([zero, -s * r1, -c * r1], axis=-1)
    dwdot = np.stack([zero, -s * a1 - c * r1 * r2, -c * a1 + s * r1 * r2], axis=-1)
    Rb = np.broadcast_to(R, w.shape)
    d_kin_lambda2 = (np.cross(dw, np.cross(w, Rb)) + np.cross(w, np.cross(dw, Rb)) + np.cross(dwdot, Rb)) / g
    df_stand = np.stack([d_up_psi, d_up_theta, d_up_lambda2 + d_kin_lambda2], axis=-1)  # (n, 3, 3)
    # Lever arm: f is linear in R, df/dR = ([w]x^2 + [w']x) / g.
    df_R = np.stack([kinematic_acceleration(e, w, wdot) for e in np.eye(3)], axis=-1) / g  # (n, 3, 3)

    # Sensor model: W = K * (M f + n(f)) + W0.
    M, N, K = triad.M, triad.nonlinearity, triad.K
    nonlinear = f * (f @ N.T)
    dW_df = K[None, :, None] * (M[None] + f[:, :, None] * N[None] + np.einsum("ni,ij->nij", f @ N.T, np.eye(3)))
    n = len(t)
    cols = []
    cols.append(np.einsum("ni,ij->nij", f @ M.T + nonlinear, np.eye(3)))  # K_x, K_y, K_z
    cols.append(np.broadcast_to(np.eye(3), (n, 3, 3)))  # W0
    fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
    mis = np.zeros((n, 3, 6))
    mis[:, 1, 0] = K[1] * fx   # alpha_x: M[1,0]
    mis[:, 0, 1] = -K[0] * fy  # alpha_y: M[0,1] = -alpha_y
    mis[:, 2, 2] = -K[2] * fx  # beta_x:  M[2,0] = -beta_x
    mis[:, 0, 3] = K[0] * fz   # beta_z:  M[0,2]
    mis[:, 2, 4] = K[2] * fy   # gamma_y: M[2,1]
    mis[:, 1, 5] = -K[1] * fz  # gamma_z: M[1,2] = -gamma_z
    cols.append(mis)
    if include_nonlinearity:
        nl = np.zeros((n, 3, 9))
        for i in range(3):
            nl[:, i, 3 * i:3 * i + 3] = K[i] * f[:, i, None] * f
        cols.append(nl)
    cols.append(dW_df @ df_stand)
    cols.append(dW_df @ df_R)
    if include_timing:
        cols.append(_timing_columns(config, t, dW_df, kinematic_acceleration(R, w, wdot) / g))
    return np.concatenate(cols, axis=-1)


def _timing_columns(config: SimulationConfig, t: np.ndarray, dW_df: np.ndarray, f_kin: np.ndarray) -> np.ndarray:
    """dW/d offset and dW/d drift (module docstring), (n, 3, 2)."""
    rig = VirtualRig(config, None)
    triad = config.truth.triad
    w_rate = (sensor_output(rig.specific_force(t + _TIME_STEP), triad)
              - sensor_output(rig.specific_force(t - _TIME_STEP), triad)) / (2 * _TIME_STEP)
    return np.stack([w_rate, -t[:, None] * w_rate + 2.0 * np.einsum("nij,nj->ni", dW_df, f_kin)], axis=-1)


def fisher_information(config: SimulationConfig, *, level_sigma_arcmin: float | None = 0.5,
                       include_nonlinearity: bool = False, include_timing: bool = True) -> np.ndarray:
    """J in SI units over every sample of the configuration's run (plus the level row)."""
    names = parameter_names(include_nonlinearity, include_timing)
    sigma_mV = config.imperfections.noise_mg * 1e-3 * config.truth.triad.K
    if np.any(sigma_mV <= 0):
        raise ValueError("the output noise must be positive for a finite Fisher information")
    t_all = config.sample_times()
    J = np.zeros((len(names), len(names)))
    for start in range(0, len(t_all), _BLOCK):
        G = output_jacobian(config, t_all[start:start + _BLOCK], include_nonlinearity,
                            include_timing) / sigma_mV[None, :, None]
        J += np.einsum("nip,niq->pq", G, G, optimize=True)
    if level_sigma_arcmin is not None and config.with_level_check:
        J += level_information(names, level_sigma_arcmin)
    return J


def level_information(names: tuple[str, ...], level_sigma_arcmin: float) -> np.ndarray:
    """The extra step's row: z = dpsi - dlambda2 measured with sigma level_sigma_arcmin."""
    h = np.zeros(len(names))
    h[names.index("delta_psi")], h[names.index("delta_lambda2")] = 1.0, -1.0
    return np.outer(h, h) / (level_sigma_arcmin * ARCMIN) ** 2


def bound_from_fisher(J: np.ndarray, names: tuple[str, ...]) -> tuple[dict[str, float | None], list[str]]:
    """sqrt(diag(J^-1)) in SI over the observable parameters, None for the others.

    Parameters that carry a null direction of J are removed one set at a time until
    what is left is regular; the others' bound is then the one with those held fixed.
    """
    d = np.sqrt(np.clip(np.diag(J), 0.0, None))
    keep: npt.NDArray[np.bool_] = d > 0
    while keep.any():
        idx = np.flatnonzero(keep)
        Jn = J[np.ix_(idx, idx)] / np.outer(d[idx], d[idx])
        eigval, eigvec = np.linalg.eigh(Jn)
        null = eigval < _NULL_EIGENVALUE * eigval.max()
        if not null.any():
            break
        share = eigvec[:, null] ** 2
        carriers = cast(npt.NDArray[np.bool_], (share >= _NULL_SHARE).any(axis=1))  # stubs: any(axis) -> array
        carriers[np.argmax(share.max(axis=1))] = True
        keep[idx[carriers]] = False
    variance = np.full(len(names), np.nan)
    if keep.any():
        variance[idx] = np.diag((eigvec / eigval) @ eigvec.T) / d[idx] ** 2
    sigma = {n: (float(np.sqrt(v)) if ok else None) for n, v, ok in zip(names, variance, keep)}
    return sigma, [n for n, ok in zip(names, keep) if not ok]


def cramer_rao(config: SimulationConfig, *, level_sigma_arcmin: float | None = 0.5,
               include_nonlinearity: bool = False, include_timing: bool = True) -> CramerRaoBound:
    """The bound of every parameter for the configuration's trajectory, rate and noise.

    The level reading z = dpsi - dlambda2 with sigma level_sigma_arcmin is one more
    measurement; None (or a config without the level check) leaves it out, and then
    dlambda2, gamma_y and gamma_z come out unobservable. With include_timing the two clocks'
    offset and drift are estimated too (only the motion shows them).
    """
    names = parameter_names(include_nonlinearity, include_timing)
    J = fisher_information(config, level_sigma_arcmin=level_sigma_arcmin,
                           include_nonlinearity=include_nonlinearity, include_timing=include_timing)
    t = config.sample_times()
    return bound_in_report_units(J, names, tuple(config.K_nominal), float(len(t) / config.sample_rate_hz), len(t))


def bound_in_report_units(J: np.ndarray, names: tuple[str, ...], K_nominal: Sequence[float], duration_s: float,
                          samples: int) -> CramerRaoBound:
    sigma_si, unobservable = bound_from_fisher(J, names)
    sigma = {n: (None if s is None else s * _REPORT_SCALE[unit_of(n)]) for n, s in sigma_si.items()}
    return CramerRaoBound(names, sigma, J, unobservable, cast(Triple, tuple(K_nominal)), duration_s, samples)


def config_with_parameters(config: SimulationConfig, theta: np.ndarray,
                           include_nonlinearity: bool = False) -> SimulationConfig:
    """config with its truth set to theta (SI, `parameter_names` order); dtheta_c goes to dtheta."""
    names = parameter_names(include_nonlinearity, include_timing=False)
    v = dict(zip(names, np.asarray(theta, dtype=float)))
    triad = config.truth.triad
    triad = replace(triad, K=np.array([v[f"K_{a}"] for a in AXES]), W0=np.array([v[f"W0_{a}"] for a in AXES]),
                    nonlinearity=(np.array([v[n] for n in NONLINEARITY_NAMES]).reshape(3, 3)
                                  if include_nonlinearity else triad.nonlinearity))
    triad = triad.with_misalignment({n: v[n] for n in MISALIGNMENT_NAMES})
    stand = StandErrors(dpsi=v["delta_psi"], dtheta=v["delta_theta_c"], dlambda2=v["delta_lambda2"])
    dR = np.array([v[f"dR_{a}"] for a in AXES])
    return replace(config, truth=replace(config.truth, triad=triad, stand=stand, delta_R_m=dR))


def parameters_of(config: SimulationConfig, include_nonlinearity: bool = False) -> np.ndarray:
    """The truth of config as a theta vector (SI, `parameter_names` order)."""
    t = config.truth
    values = [*t.triad.K, *t.triad.W0, *(getattr(t.triad, n) for n in MISALIGNMENT_NAMES)]
    if include_nonlinearity:
        values += list(t.triad.nonlinearity.ravel())
    values += [t.stand.dpsi, t.stand.dtheta_c, t.stand.dlambda2, *t.delta_R_m]
    return np.array(values, dtype=float)


def maximum_likelihood(config: SimulationConfig, outputs: np.ndarray, level_arcmin: float | None = None, *,
                       level_sigma_arcmin: float = 0.5, iterations: int = 3) -> np.ndarray:
    """The efficient estimator the bound speaks of, to verify it by simulation.

    Gauss–Newton on the output-error model from config's truth (the linearisation
    point) with outputs recorded at config.sample_times() along config's commanded
    motion. Not a calibration method: it knows the motion exactly (so no timing to estimate).
    Returns theta (SI, without the timing).
    """
    t = config.sample_times()
    names = parameter_names(include_timing=False)
    sigma_mV = config.imperfections.noise_mg * 1e-3 * config.truth.triad.K
    theta = parameters_of(config)
    for _ in range(iterations):
        at = config_with_parameters(config, theta)
        G = output_jacobian(at, t, include_timing=False) / sigma_mV[None, :, None]
        predicted = sensor_output(VirtualRig(at, None).specific_force(t), at.truth.triad)
        r = (outputs - predicted) / sigma_mV
        J = np.einsum("nip,niq->pq", G, G, optimize=True)
        b = np.einsum("nip,ni->p", G, r, optimize=True)
        if level_arcmin is not None:
            h = level_information(names, level_sigma_arcmin)
            J += h
            residual = level_arcmin * ARCMIN - (theta[names.index("delta_psi")] - theta[names.index("delta_lambda2")])
            b += h[:, names.index("delta_psi")] * residual
        theta = theta + np.linalg.solve(J, b)
    return theta
