"""The free-hand gyro calibration of Tedaldi, Pretto & Menegatti (2014), as imu_tk does it.

The accelerometers are calibrated first (the scalar method); their still dwells give the
gravity direction u_k in the instrument frame. Between consecutive dwells the corrected gyro
rates are integrated (imu_tk's RK4, estimator/gyro/integrate.py) to R_k, and the fit
(Levenberg-Marquardt) makes R_k^T u_k meet u_(k+1). The parameters are imu_tk's
(calibrateAccGyro in src/calibration.cpp), so the fit is like for like with it:

    omega = T K (G - b),   T = [[1, -m_yz, m_zy], [m_xz, 1, -m_zx], [-m_xy, m_yx, 1]],  K = diag(s)

rad/s from output units, with b the mean over the initial still period and held fixed (imu_tk's
default). to_gyro_params() turns this into METHOD.md section 11's model; Gs is not observable
at rest and free-hand motion holds no reference, so it is left out (None).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg
from scipy.optimize import least_squares

from ..dwell import CalibrationInputError, Dwell, MovingVariance
from ..model import ARCMIN, AXES, DEG, MISALIGNMENT_NAMES
from ..results import CalibrationResult, ParameterSet
from ..runfile import RunData
from ..scalar import calibrate_scalar
from ..triad_frame import parameter_set, sensitivity_matrix
from .integrate import StepQuaternions, rk4_steps, segment_rotations
from .model import GyroParams

MIN_TRANSITIONS = 5   # nine parameters, two residuals that count per transition


@dataclass(frozen=True)
class FreeHandDetection:
    """Still-dwell detection on the accelerometer outputs; the defaults are imu_tk's library's."""

    init_still_s: float = 30.0
    window_samples: int = 101
    threshold_multiplier: float | None = None   # None: swept 2..10 by the scalar fit (smallest chi2/dof)
    samples_per_dwell: int = 100                # dwells shorter are dropped; the scalar fit uses their first ones


# imu_tk's demo on its Xsens recording: a 50 s initial still period; its sweep (smallest cost) chose 6 there
IMU_TK_DEMO = FreeHandDetection(init_still_s=50.0, threshold_multiplier=6.0)


@dataclass(frozen=True)
class ImuTkGyro:
    """imu_tk's gyro parameters: m = (m_yz, m_zy, m_zx, m_xz, m_xy, m_yx) rad, s in (rad/s) per output unit,
    b in output units."""

    misalignment: np.ndarray
    scale: np.ndarray
    bias: np.ndarray

    @property
    def T(self) -> npt.NDArray[np.float64]:
        yz, zy, zx, xz, xy, yx = self.misalignment
        return np.array([[1.0, -yz, zy], [xz, 1.0, -zx], [-xy, yx, 1.0]])

    def rates_rad_s(self, outputs: np.ndarray) -> npt.NDArray[np.float64]:
        rates: npt.NDArray[np.float64] = (outputs - self.bias) @ (self.T * self.scale).T
        return rates


def to_gyro_params(imu_tk: ImuTkGyro) -> GyroParams:
    """omega = T K (G - b)  <=>  G = diag(Kg) Mg omega + B: diag(Kg) Mg = (T K)^-1, per deg/s, Mg unit-diagonal."""
    S = np.linalg.inv(imu_tk.T * imu_tk.scale) * DEG
    Kg = np.diag(S).copy()
    M = S / Kg[:, None]
    angles = {"alpha_y": -M[0, 1], "beta_z": M[0, 2], "alpha_x": M[1, 0], "gamma_z": -M[1, 2],
              "beta_x": -M[2, 0], "gamma_y": M[2, 1]}
    return GyroParams(Kg, imu_tk.bias, {n: float(angles[n] / ARCMIN) for n in MISALIGNMENT_NAMES})


def _flat(params: GyroParams) -> np.ndarray:
    return np.concatenate([params.Kg, [params.angles_arcmin[n] for n in MISALIGNMENT_NAMES]])


@dataclass(frozen=True)
class FreeHandGyroResult:
    params: GyroParams        # in the frame of the accelerometer calibration the gravity directions came from
    sigma: GyroParams         # one standard deviation of each, type A (the fit's scatter and the bias's mean)
    imu_tk: ImuTkGyro
    cost: float               # 1/2 sum of squared residuals: what imu_tk prints as the gyro's residual
    transitions: int


def imu_tk_frame(A: np.ndarray) -> npt.NDArray[np.float64]:
    """An accelerometer matrix A (rows the sensitive axes) in imu_tk's frame: z axis along z, y axis in the
    y-z plane, i.e. A rotated to upper-triangular form with a positive diagonal (A = R Q)."""
    R, _ = scipy.linalg.rq(A)
    upper: npt.NDArray[np.float64] = R * np.sign(np.diag(R))[None, :]
    return upper


def gravity_directions(A: np.ndarray, W0: np.ndarray, outputs: np.ndarray, dwells: list[Dwell]) -> np.ndarray:
    """The unit specific force of each dwell: A^-1 (mean W - W0) over the whole dwell, as imu_tk takes it."""
    means = np.array([outputs[d.start:d.stop].mean(axis=0) for d in dwells])
    f = np.linalg.solve(A, (means - W0).T).T
    directions: np.ndarray = f / np.linalg.norm(f, axis=1)[:, None]
    return directions


def _transitions(dwells: list[Dwell]) -> list[tuple[int, int]]:
    """imu_tk integrates from a dwell's last sample to the sample before the next dwell's first."""
    return [(a.stop - 1, b.start - 1) for a, b in zip(dwells, dwells[1:])]


def fit_gyro(t: np.ndarray, gyro: np.ndarray, init_samples: int, directions: np.ndarray, dwells: list[Dwell],
             scale0: float, steps: StepQuaternions = rk4_steps,
             direction_errors: np.ndarray | None = None) -> FreeHandGyroResult:
    """imu_tk's fit from T = I, K = scale0 (rad/s per output unit), b held at the mean of the first
    init_samples (the initial still period); `steps` the integration scheme (imu_tk's RK4).

    The sigmas combine the fit's scatter with what the held inputs' errors move it by: the bias's
    (its mean's standard error) and, given direction_errors (m, dwells, 3), each of m independent
    one-sigma changes of the gravity directions (the accelerometer calibration's).
    """
    still = gyro[:init_samples]
    bias, bias_sigma = still.mean(axis=0), still.std(axis=0, ddof=1) / np.sqrt(init_samples)  # white noise
    segments = _transitions(dwells)
    if len(segments) < MIN_TRANSITIONS:
        raise CalibrationInputError(f"{len(dwells)} still dwells give {len(segments)} rotations between them; "
                                    f"the free-hand gyro fit needs at least {MIN_TRANSITIONS}")
    used = np.unique(np.concatenate([np.arange(first, last + 1) for first, last in segments]))
    sub_t, sub_gyro = t[used], gyro[used]
    sub_segments = [(int(np.searchsorted(used, first)), int(np.searchsorted(used, last))) for first, last in segments]

    def rotations(p: np.ndarray, b: np.ndarray) -> np.ndarray:
        return segment_rotations(sub_t, ImuTkGyro(p[:6], p[6:], b).rates_rad_s(sub_gyro), sub_segments, steps)

    def mismatch(R: np.ndarray, u: np.ndarray) -> npt.NDArray[np.float64]:
        r: npt.NDArray[np.float64] = (np.einsum("kji,kj->ki", R, u[:-1]) - u[1:]).ravel()
        return r

    fit = least_squares(lambda p: mismatch(rotations(p, bias), directions),
                        np.concatenate([np.zeros(6), np.full(3, scale0)]), method="lm", x_scale="jac")
    # Each residual is a difference of unit vectors: two of its three components carry information.
    dof = 2 * len(segments) - fit.x.size
    cov = np.linalg.inv(fit.jac.T @ fit.jac) * float(fit.fun @ fit.fun) / dof
    shift = -np.linalg.pinv(fit.jac)   # d(parameters) / d(residuals) at the solution
    R = rotations(fit.x, bias)
    moved = [mismatch(rotations(fit.x, bias + db), directions) - fit.fun for db in np.diag(bias_sigma)]
    moved += [mismatch(R, directions + du) - fit.fun for du in ([] if direction_errors is None else direction_errors)]
    for dr in moved:
        dp = shift @ dr
        cov += np.outer(dp, dp)
    best = ImuTkGyro(fit.x[:6], fit.x[6:], bias)
    convert = _conversion_jacobian(best)
    sigma_flat = np.sqrt(np.diag(convert @ cov @ convert.T))
    sigma = GyroParams(sigma_flat[:3], bias_sigma, dict(zip(MISALIGNMENT_NAMES, sigma_flat[3:].tolist())))
    return FreeHandGyroResult(to_gyro_params(best), sigma, best, 0.5 * float(fit.fun @ fit.fun), len(segments))


def _conversion_jacobian(imu_tk: ImuTkGyro) -> np.ndarray:
    """d(Kg, angles) / d(m, s), central differences (to_gyro_params is smooth and cheap)."""
    p = np.concatenate([imu_tk.misalignment, imu_tk.scale])
    deltas = np.where(np.arange(9) < 6, 1e-7, 1e-7 * np.abs(p))
    columns = []
    for i, h in enumerate(deltas):
        dp = np.zeros(9)
        dp[i] = h
        hi = _flat(to_gyro_params(ImuTkGyro((p + dp)[:6], (p + dp)[6:], imu_tk.bias)))
        lo = _flat(to_gyro_params(ImuTkGyro((p - dp)[:6], (p - dp)[6:], imu_tk.bias)))
        columns.append((hi - lo) / (2 * h))
    return np.column_stack(columns)


@dataclass(frozen=True)
class FreeHandCalibration:
    gyro: FreeHandGyroResult
    accel: CalibrationResult
    dwells: list[Dwell]
    threshold_multiplier: float
    directions: np.ndarray    # each dwell's gravity direction, in the frame asked for
    init_samples: int         # the initial still period the bias is the mean of


def calibrate_free_hand(acc: RunData, gyro: npt.ArrayLike, Kg_nominal: float, *,
                        detection: FreeHandDetection = FreeHandDetection(),
                        frame: str = "scalar") -> FreeHandCalibration:
    """Accelerometers by the scalar method, then the gyro by imu_tk's fit, on one free-hand recording.

    gyro: the gyro outputs (n, 3) sampled with acc.outputs; Kg_nominal: output units per deg/s, the
    starting scale. frame "scalar" gives the gyro's Mg in the scalar result's frame (x axis along
    the x accelerometer, y in the x-y plane), "imu_tk" in imu_tk's (z along z, y in the y-z plane).
    """
    gyro = np.asarray(gyro, dtype=float)
    if gyro.shape != acc.outputs.shape:
        raise CalibrationInputError(f"the gyro outputs have shape {gyro.shape}; expected {acc.outputs.shape}, "
                                    "one row per accelerometer sample")
    if not np.isfinite(gyro).all():
        row = int(np.flatnonzero(~np.isfinite(gyro).all(axis=1))[0])
        raise CalibrationInputError(f"the gyro outputs are not finite from sample {row}; drop or repair those rows")
    if not (np.isfinite(Kg_nominal) and Kg_nominal > 0):
        raise CalibrationInputError(f"the gyro's nominal scale {Kg_nominal} is not a positive number of output "
                                    "units per deg/s")
    if frame not in ("scalar", "imu_tk"):
        raise CalibrationInputError(f"unknown frame {frame!r}; use scalar or imu_tk")
    accel = calibrate_scalar(acc, detector="signal", threshold_multiplier=detection.threshold_multiplier,
                             first_samples=detection.samples_per_dwell, min_dwell_s=0.0,
                             init_still_s=detection.init_still_s, window_samples=detection.window_samples, trim_s=0.0)
    multiplier = float(accel.extra["threshold_multiplier"])
    mv = MovingVariance(acc.t, acc.outputs, detection.init_still_s, detection.window_samples)
    dwells = mv.dwells(multiplier, detection.samples_per_dwell)
    directions = _directions(accel.values, frame, acc.outputs, dwells)
    result = fit_gyro(acc.t, gyro, mv.init_samples, directions, dwells, DEG / Kg_nominal,
                      direction_errors=_direction_errors(accel, frame, acc.outputs, dwells))
    return FreeHandCalibration(result, accel, dwells, multiplier, directions, mv.init_samples)


def _directions(values: ParameterSet, frame: str, outputs: np.ndarray, dwells: list[Dwell]) -> np.ndarray:
    A = sensitivity_matrix(values)
    return gravity_directions(imu_tk_frame(A) if frame == "imu_tk" else A, np.asarray(values.W0_mV, float),
                              outputs, dwells)


def _direction_errors(accel: CalibrationResult, frame: str, outputs: np.ndarray, dwells: list[Dwell]) -> np.ndarray:
    """How each accelerometer parameter's one-sigma error moves the directions (m, dwells, 3); the scalar
    result states no correlations, so they are taken as independent."""
    values, sigma = accel.flat(), accel.flat_sigma()
    base = _directions(accel.values, frame, outputs, dwells)
    changes = []
    for name, s in sigma.items():
        value = values[name]
        if s is None or value is None:
            continue
        moved = {**values, name: value + s}
        angles = {n: moved[n] for n in MISALIGNMENT_NAMES}
        perturbed = parameter_set([moved[f"K_{a}"] for a in AXES], [moved[f"W0_{a}"] for a in AXES], angles)
        changes.append(_directions(perturbed, frame, outputs, dwells) - base)
    return np.array(changes)
