"""The standard (static) method: linear least squares over the dwell positions.

Each dwell's mean output is modelled with the gravity direction computed from the angle
readings on a level stand (estimator.model.gravity_in_platter):

    W_i = a_i . f + W0_i + sum_j c_ij f_i f_j,    a_i = K_i m_i (row i of diag(K) M),  c_ij = K_i K_ij

one independent fit per axis. A nonlinear term enters only where the plan excites it
(its column is not a combination of the others), else K_ij is null. The fit is the
per-sample least squares done on sufficient statistics: weights are the dwells' sample
counts and the residual variance includes the scatter within each dwell, so the sigmas
rest on all samples. Levelling errors are not observable here and bias the result
(seed eq. 6; docs/static_scalar.md).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .dwell import CalibrationInputError, dwell_records, dwell_statistics, find_dwells, require_positions
from .model import ARCMIN, AXES, MISALIGNMENT_NAMES, gravity_in_platter
from .nominal import Nominal
from .results import CalibrationResult, ParameterSet
from .runfile import RunData

MIN_POSITIONS = 6
# Where each angle sits in M (METHOD.md section 3) and its sign there.
ANGLE_IN_M = {"alpha_y": (0, 1, -1), "beta_z": (0, 2, 1), "alpha_x": (1, 0, 1),
              "gamma_z": (1, 2, -1), "beta_x": (2, 0, -1), "gamma_y": (2, 1, 1)}


def _adds_rank(X: np.ndarray, column: np.ndarray) -> bool:
    """Whether the plan excites this term: it must reach 0.01 g^2 somewhere and be new."""
    if np.abs(column).max() < 0.01:
        return False
    scaled = np.column_stack([X, column])
    scaled = scaled / np.maximum(np.linalg.norm(scaled, axis=0), 1e-300)
    adds: bool = np.linalg.matrix_rank(scaled, tol=1e-6) > X.shape[1]
    return adds


def _fit_axis(f: np.ndarray, y: np.ndarray, counts: np.ndarray, within_ss: float, axis: int,
              nonlinearity: bool) -> tuple[np.ndarray, np.ndarray, list[int], np.ndarray]:
    """Weighted LS of one axis; returns parameters, their covariance and the nonlinear columns used."""
    X = np.column_stack([f, np.ones(len(f))])
    used = []
    if nonlinearity:
        for j in range(3):
            column = f[:, axis] * f[:, j]
            if len(f) > X.shape[1] + 1 and _adds_rank(X, column):
                X = np.column_stack([X, column])
                used.append(j)
    p = X.shape[1]
    if len(f) <= p or np.linalg.matrix_rank(X / np.linalg.norm(X, axis=0), tol=1e-6) < p:
        raise CalibrationInputError(f"the {len(f)} dwell positions do not determine the {p} parameters of "
                                    f"axis {AXES[axis]}: every axis must see +g, -g and 0")
    sw = np.sqrt(counts)
    theta, *_ = np.linalg.lstsq(X * sw[:, None], y * sw, rcond=None)
    residual = y - X @ theta
    dof = int(counts.sum()) - p
    s2 = (within_ss + float(counts @ residual**2)) / dof
    cov = s2 * np.linalg.inv((X * counts[:, None]).T @ X)
    return theta, cov, used, residual


def _decompose(theta: np.ndarray, cov: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """From (a_i, W0_i, c_i...) to (K_i, m_ij, W0_i, K_ij...): divide all but K_i and W0_i by K_i."""
    K = theta[axis]
    out = theta.copy()
    J = np.eye(len(theta))
    for k in range(len(theta)):
        if k in (axis, 3):
            continue
        out[k] = theta[k] / K
        J[k, k] = 1.0 / K
        J[k, axis] = -theta[k] / K**2
    return out, J @ cov @ J.T


def calibrate_static(run: RunData, *, nonlinearity: bool = True, first_samples: int | None = None,
                     **detection: Any) -> CalibrationResult:
    """The standard method on a run with angle readings. detection: options of find_dwells."""
    if run.angles_rad is None:
        raise CalibrationInputError("the static method needs the stand's angle readings and this run has none; "
                                    "use the scalar method for free-hand data")
    dwells = find_dwells(run, detector="angles", **detection)
    require_positions(dwells, MIN_POSITIONS, "static")
    stats = dwell_statistics(run.outputs, dwells, first_samples)
    angles = dwell_statistics(run.angles_rad, dwells, first_samples).mean
    f = gravity_in_platter(angles[:, 0], angles[:, 1])

    K, W0, sK, sW0 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    m, sm = np.eye(3), np.zeros((3, 3))
    nl: list[list[float | None]] = [[None] * 3 for _ in range(3)]
    snl: list[list[float | None]] = [[None] * 3 for _ in range(3)]
    rms = []
    for i in range(3):
        theta, cov, used, residual = _fit_axis(f, stats.mean[:, i], stats.count, stats.within_ss[i], i, nonlinearity)
        values, vcov = _decompose(theta, cov, i)
        sig = np.sqrt(np.diag(vcov))
        K[i], sK[i], W0[i], sW0[i] = values[i], sig[i], values[3], sig[3]
        for j in range(3):
            if j != i:
                m[i, j], sm[i, j] = values[j], sig[j]
        for k, j in enumerate(used):
            nl[i][j], snl[i][j] = float(values[4 + k]), float(sig[4 + k])
        rms.append(float(np.sqrt(np.mean(residual**2)) / K[i] * 1e3))

    def angles_of(matrix: np.ndarray) -> dict[str, float]:
        return {n: float(ANGLE_IN_M[n][2] * matrix[ANGLE_IN_M[n][0], ANGLE_IN_M[n][1]] / ARCMIN)
                for n in MISALIGNMENT_NAMES}

    any_nl = any(v is not None for row in nl for v in row)
    values = ParameterSet(tuple(map(float, K)), tuple(map(float, W0)), angles_of(m),
                          tuple(map(tuple, nl)) if any_nl else None)
    sigma = ParameterSet(tuple(map(float, sK)), tuple(map(float, sW0)),
                         {n: abs(v) for n, v in angles_of(sm).items()},
                         tuple(map(tuple, snl)) if any_nl else None)
    extra = Nominal.from_meta(run.meta).to_extra()
    extra.update({"dwells": dwell_records(dwells), "dwell_residual_rms_mg": rms})
    return CalibrationResult("static", values, sigma, run.duration_s, run.samples, extra=extra, notes=(
        f"{len(dwells)} dwell positions; stand assumed level: its levelling errors bias W0 and the angles",))
