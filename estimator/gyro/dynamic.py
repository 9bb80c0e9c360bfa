"""The dynamic method for the gyro triad: the accelerometers' harmonic run, a second estimator fed
by the accelerometer filter's timing and stand (docs/dynamic.md, "The gyro beside the filter").

One clock serves both triads (METHOD.md section 9), so the gyro row stamped t belongs to the
readings at t + L, L = offset - drift t, with the filter's estimate; the angle sensor's zero
dlambda2 (which turns the reference rate between the platter's y and z), the levelling (Earth's
rate) and the lever arm (f) are the filter's estimates too. Given them, per axis

    G_i = a_i . omega + c_i . f + B_i,   a_i = Kg_i m_i,  c_i = Kg_i Gs_i

is linear, so the estimator is recursive least squares in information form (a linear Kalman
filter of constant states from a diffuse prior): each chunk adds to X^T X, X^T Y, Y^T Y. The
three axes share one design X = [omega, f, 1]; each has its own noise, from its residuals.
"""
from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError
from ..model import ARCMIN, AXES, gravity_in_platter, kinematic_acceleration, platter_rate
from ..results import CalibrationResult
from .model import DEFAULT_WINDOW_S, Site, angle_rates, earth_rate_dps
from .rate_table import GS_CONDITION_LIMIT, OFF_DIAGONAL
from .results import GS_NAMES, GyroResult, GyroUncertainty, TypeB, flat, from_flat
from .runfile import GyroRun, GyroSpec

METHOD_NAME = "dynamic"
COLUMNS = 7                  # omega (3), f (3), the bias
MAX_LAG_S = 0.1              # the accelerometer filter follows no larger lag (estimator/dynamic/timing.py)
CHUNK_SAMPLES = 10_000       # rows per update of the one-pass calibration, as the accelerometer filter's


@dataclass(frozen=True)
class SharedFrame:
    """What the accelerometer filter gives the gyro: the two clocks, the stand and the lever arm.

    offset_s and drift as METHOD.md section 9; the stand's angles in rad (true lambda2 = reading +
    dlambda2); the lever arm in m. `sigma` holds the 1-sigma of offset_s, drift and dlambda2, the
    type-B sources of the gyro's budget (the levelling and lever arm move it by far less).
    """

    offset_s: float = 0.0
    drift: float = 0.0
    dlambda2: float = 0.0
    dpsi: float = 0.0
    dtheta_c: float = 0.0
    lever_arm_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sigma: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def from_values(cls, values: Mapping[str, float | None], sigma: Mapping[str, float | None],
                    R_nominal_mm: tuple[float, ...]) -> SharedFrame:
        """From the accelerometer filter's flat values (a DynamicSnapshot's or a result's, report units)."""
        def value(name: str, scale: float, source: Mapping[str, float | None] = values) -> float:
            v = source.get(name)
            return 0.0 if v is None else float(v) * scale
        lever = tuple((r + value(f"dR_{a}", 1.0)) / 1e3 for r, a in zip(R_nominal_mm, AXES))
        return cls(value("offset_ms", 1e-3), value("drift_ppm", 1e-6), value("delta_lambda2", ARCMIN),
                   value("delta_psi", ARCMIN), value("delta_theta_c", ARCMIN), (lever[0], lever[1], lever[2]),
                   {"offset_s": value("offset_ms", 1e-3, sigma), "drift": value("drift_ppm", 1e-6, sigma),
                    "dlambda2": value("delta_lambda2", ARCMIN, sigma)})

    @classmethod
    def from_result(cls, result: CalibrationResult, R_nominal_mm: tuple[float, ...]) -> SharedFrame:
        return cls.from_values(result.flat(), result.flat_sigma(), R_nominal_mm)

    def lag_s(self, t: np.ndarray) -> np.ndarray:
        lag: np.ndarray = np.clip(self.offset_s - self.drift * t, -MAX_LAG_S, MAX_LAG_S)
        return lag


def design(t: np.ndarray, t_readings: np.ndarray, angles_rad: np.ndarray, rates: np.ndarray, frame: SharedFrame,
           site: Site | None, g_mps2: float) -> np.ndarray:
    """X = [omega, f, 1] for the rows stamped t, (n, 7): the readings (stamped t_readings, with their
    rates in rad/s) interpolated at t + L; omega in deg/s with Earth's, f in g."""
    at = t + frame.lag_s(t)
    angles = np.unwrap(angles_rad, axis=0)
    l1, l2 = (np.interp(at, t_readings, angles[:, k]) for k in (0, 1))
    l2 = l2 + frame.dlambda2
    r1, r2 = (np.interp(at, t_readings, rates[:, k]) for k in (0, 1))
    w = platter_rate(l2, r1, r2)
    omega = np.degrees(w) + earth_rate_dps(site, l1, l2, frame.dpsi, frame.dtheta_c)
    # f: gravity and the centripetal term; the tangential one (< 0.5 mg on the harmonic law) times a
    # MEMS Gs is 2e-5 deg/s, far below the noise
    f = (gravity_in_platter(l1, l2, frame.dpsi, frame.dtheta_c)
         + kinematic_acceleration(np.asarray(frame.lever_arm_m), w, np.zeros_like(w)) / g_mps2)
    return np.hstack([omega, f, np.ones((len(t), 1))])


@dataclass(frozen=True)
class GyroSnapshot:
    """The live estimate after a chunk: flat names (results.flat), output units, arcmin, (deg/s)/g."""

    t_s: float
    values: dict[str, float]
    sigma: dict[str, float]


def parameters(coef: np.ndarray, covariances: np.ndarray) -> tuple[dict[str, float], dict[str, float]]:
    """Kg, the angles, Gs and B and their sigmas from each axis's coefficients (7, 3) and their
    covariances (3, 7, 7): Kg_i = a_ii, angle = sign a_ij / a_ii (arcmin), Gs_ij = c_ij / a_ii (the
    delta method)."""
    values: dict[str, float] = {}
    sigmas: dict[str, float] = {}
    for i, axis in enumerate(AXES):
        c, kg = coef[:, i], coef[i, i]
        named: list[tuple[str, int, float]] = [(f"Kg_{axis}", i, 0.0), (f"B_{axis}", COLUMNS - 1, 0.0)]
        named += [(OFF_DIAGONAL[(i, j)][0], j, OFF_DIAGONAL[(i, j)][1] / ARCMIN) for j in range(3) if j != i]
        named += [(GS_NAMES[3 * i + j], 3 + j, 1.0) for j in range(3)]
        for name, k, scale in named:
            grad = np.zeros(COLUMNS)
            if scale == 0.0:
                grad[k], value = 1.0, c[k]
            else:
                grad[k], grad[i], value = scale / kg, -scale * c[k] / kg**2, scale * c[k] / kg
            values[name], sigmas[name] = float(value), float(np.sqrt(grad @ covariances[i] @ grad))
    return values, sigmas


class _Sums:
    """The information form's sums: X = [omega, f, 1] and z = [omega', -t omega'] (what a residual
    lag dL and drift dd add: diag(Kg) Mg (omega' dL - t omega' dd)), y the outputs less B_nominal."""

    def __init__(self) -> None:
        self.xx, self.xz, self.zz = np.zeros((COLUMNS, COLUMNS)), np.zeros((COLUMNS, 6)), np.zeros((6, 6))
        self.xy, self.zy, self.yy = np.zeros((COLUMNS, 3)), np.zeros((6, 3)), np.zeros(3)
        self.n = 0

    def add(self, x: np.ndarray, z: np.ndarray, y: np.ndarray) -> None:
        self.xx += x.T @ x
        self.xz += x.T @ z
        self.zz += z.T @ z
        self.xy += x.T @ y
        self.zy += z.T @ y
        self.yy += np.einsum("ni,ni->i", y, y)
        self.n += len(x)


def _timing_map(a_i: np.ndarray) -> np.ndarray:
    """(2, 6): z's six columns into axis i's two timing columns, a_i = Kg_i m_i."""
    p = np.zeros((2, 6))
    p[0, :3], p[1, 3:] = a_i, a_i
    return p


def solve(sums: _Sums, timing_sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each axis's coefficients (7, 3), their covariances (3, 7, 7) and the residual lag and drift (2,).

    First each axis alone (its noise from its residuals, and a_i for the timing columns), then the
    three axes jointly with the shared lag and drift, each weighted by its noise, the filter's sigmas
    of offset (s) and drift their prior; one that is 0 (given, not estimated) is held. One
    Gauss-Newton step: dL is a fraction of a millisecond, its bilinear term negligible."""
    free = np.flatnonzero(timing_sigma > 0)
    k = len(free)
    coef = np.linalg.solve(sums.xx, sums.xy)
    delta = np.zeros(2)
    maps = [_timing_map(coef[:3, i])[free] for i in range(3)]
    for _ in range(2):
        variance = np.empty(3)
        for i, p in enumerate(maps):
            c, u = coef[:, i], p.T @ delta[free]
            ss = (sums.yy[i] - 2 * (c @ sums.xy[:, i] + u @ sums.zy[:, i]) + c @ sums.xx @ c
                  + 2 * c @ sums.xz @ u + u @ sums.zz @ u)
            variance[i] = max(ss, 0.0) / (sums.n - COLUMNS - k)
        size = 3 * COLUMNS + k
        normal, rhs = np.zeros((size, size)), np.zeros(size)
        shared = slice(3 * COLUMNS, size)
        normal[shared, shared] = np.diag(1.0 / timing_sigma[free] ** 2)
        for i, p in enumerate(maps):
            block, w = slice(COLUMNS * i, COLUMNS * (i + 1)), 1.0 / variance[i]
            normal[block, block] = w * sums.xx
            normal[block, shared] = w * sums.xz @ p.T
            normal[shared, block] = normal[block, shared].T
            normal[shared, shared] += w * p @ sums.zz @ p.T
            rhs[block] = w * sums.xy[:, i]
            rhs[shared] += w * p @ sums.zy[:, i]
        cov = np.linalg.inv(normal)
        solution = cov @ rhs
        coef = solution[:3 * COLUMNS].reshape(3, COLUMNS).T.copy()
        delta[free] = solution[shared]
    covariances = np.stack([cov[COLUMNS * i:COLUMNS * (i + 1), COLUMNS * i:COLUMNS * (i + 1)] for i in range(3)])
    return coef, covariances, delta


class DynamicGyroEstimator:
    """The live gyro estimator: update() with each chunk of (t, angles, gyro outputs) and the
    accelerometer filter's latest frame, finish() at the run's end.

    Rows are taken once their readings at t + L have a whole derivative window after them; the
    buffer keeps that window and the largest lag before the first row not yet taken, so the
    reference rate of every row is the whole run's (model.reference_rate's derivative). The
    frame's lag is refined by the gyro's own data (a residual offset and drift with the filter's
    sigmas as their prior): the gyro sees the lag through omega' better than the accelerometers do.
    """

    def __init__(self, spec: GyroSpec, site: Site | None, g_mps2: float, window_s: float = DEFAULT_WINDOW_S) -> None:
        self._site, self._g, self._window_s = site, g_mps2, window_s
        self._offset = np.asarray(spec.B_nominal, dtype=float)      # the sums take G - B_nominal
        self._sums = _Sums()
        self._timing_sigma = np.zeros(2)       # the latest frame's: the prior of the residual lag
        self._t, self._angles, self._gyro = np.empty(0), np.empty((0, 2)), np.empty((0, 3))
        self._next = 0                      # buffer index of the first row not yet taken
        self.track: list[GyroSnapshot] = []

    @property
    def samples(self) -> int:
        return self._sums.n

    def update(self, t_s: np.ndarray, angles_rad: np.ndarray, gyro: np.ndarray,
               frame: SharedFrame) -> GyroSnapshot | None:
        self._t = np.concatenate([self._t, t_s])
        self._angles = np.concatenate([self._angles, angles_rad])
        self._gyro = np.concatenate([self._gyro, gyro - self._offset])
        if len(self._t) < 2:
            return None
        step = float(np.median(np.diff(self._t)))
        margin_s = MAX_LAG_S + (self._window_s + 4 * step)
        stop = int(np.searchsorted(self._t, self._t[-1] - margin_s))
        return self._take(stop, frame)

    def finish(self, frame: SharedFrame) -> GyroSnapshot | None:
        return self._take(len(self._t), frame)

    def _take(self, stop: int, frame: SharedFrame) -> GyroSnapshot | None:
        if stop <= self._next:
            return None
        rates = angle_rates(self._t, self._angles, self._window_s)
        t = self._t[self._next:stop]
        x = design(t, self._t, self._angles, rates, frame, self._site, self._g)
        h = self._window_s / 2      # omega' by a central difference: (h / 12 s)^2 / 6 ~ 1e-5 of it
        later, earlier = (design(t + dt, self._t, self._angles, rates, frame, self._site, self._g)[:, :3]
                          for dt in (h, -h))
        omega_dot = (later - earlier) / (2 * h)
        self._sums.add(x, np.hstack([omega_dot, -t[:, None] * omega_dot]), self._gyro[self._next:stop])
        self._timing_sigma = np.array([frame.sigma.get("offset_s", 0.0), frame.sigma.get("drift", 0.0)])
        keep_from = int(np.searchsorted(self._t, self._t[stop - 1] - 2 * MAX_LAG_S - self._window_s)) - 4
        keep_from = max(0, min(keep_from, stop))
        self._t, self._angles, self._gyro = self._t[keep_from:], self._angles[keep_from:], self._gyro[keep_from:]
        self._next = stop - keep_from
        snapshot = self.snapshot(float(self._t[self._next - 1]))
        if snapshot is not None:
            self.track.append(snapshot)
        return snapshot

    def separated(self) -> bool:
        """Whether the rows so far tell every coefficient apart (the normalised design's condition)."""
        d = np.sqrt(np.diag(self._sums.xx))
        if self.samples <= COLUMNS + 2 or np.any(d == 0):
            return False
        return bool(np.linalg.cond(self._sums.xx / np.outer(d, d)) < GS_CONDITION_LIMIT**2)

    def coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """solve() on the rows so far, the bias coefficient in output units again."""
        coef, covariances, delta = solve(self._sums, self._timing_sigma)
        coef[COLUMNS - 1] += self._offset
        return coef, covariances, delta

    def snapshot(self, t_s: float) -> GyroSnapshot | None:
        if not self.separated():
            return None
        coef, covariances, _ = self.coefficients()
        values, sigma = parameters(coef, covariances)
        return GyroSnapshot(t_s, values, sigma)


def _chunks(imu: GyroRun, size: int) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    run = imu.run
    assert run.angles_rad is not None and imu.gyro is not None  # checked by the caller
    for start in range(0, run.samples, size):
        rows = slice(start, start + size)
        yield run.t[rows], run.angles_rad[rows], imu.gyro[rows]


def _one_pass(imu: GyroRun, frame: SharedFrame, window_s: float, chunk_samples: int) -> DynamicGyroEstimator:
    assert imu.spec is not None  # a run with gyro columns has its block (runfile.py)
    estimator = DynamicGyroEstimator(imu.spec, imu.site, imu.run.meta.g_mps2, window_s)
    for chunk in _chunks(imu, chunk_samples):
        estimator.update(*chunk, frame)
    estimator.finish(frame)
    return estimator


@dataclass(frozen=True)
class DynamicGyroCalibration:
    result: GyroResult
    track: list[GyroSnapshot]


# The accelerometer filter's estimates the budget moves, one sigma each, by refitting.
# The clocks are refined by the gyro's own data (their sigmas its prior), so only dlambda2 is left:
# it turns omega between y and z exactly as gamma_y and gamma_z do, and the gyro cannot tell them apart.
_SOURCES = (("dlambda2", "the accelerometer filter's angle zero dlambda2", "arcmin", 1 / ARCMIN),)


def calibrate_gyro_dynamic(imu: GyroRun, accel: CalibrationResult, window_s: float = DEFAULT_WINDOW_S,
                           chunk_samples: int = CHUNK_SAMPLES) -> DynamicGyroCalibration:
    """The gyro's parameters on a dynamic run, with the accelerometers' dynamic result `accel` of the
    same run (its timing, stand and lever arm). Type A from the residuals; type B: what each of the
    filter's offset, drift and dlambda2, moved by its sigma, moves the fit by."""
    run = imu.run
    if imu.gyro is None or run.angles_rad is None:
        raise InputError("the dynamic gyro method needs a run with gyro columns (gx_, gy_, gz_) and angle readings")
    frame = SharedFrame.from_result(accel, run.meta.R_nominal_mm)
    live = _one_pass(imu, frame, window_s, chunk_samples)
    if not live.separated():
        raise InputError("the run's motion does not separate the gyro's scale, misalignment, g-sensitivity and "
                         "bias: the dynamic gyro method needs the harmonic law of METHOD.md section 5")
    values, type_a = parameters(*live.coefficients()[:2])
    sources = []
    for key, label, unit, scale in _SOURCES:
        sigma = float(frame.sigma.get(key, 0.0))
        if sigma > 0:
            moved = replace(frame, **{key: getattr(frame, key) + sigma})
            moved_values = parameters(*_one_pass(imu, moved, window_s, chunk_samples).coefficients()[:2])[0]
            sources.append((label, sigma * scale, unit, {n: (moved_values[n] - values[n]) / (sigma * scale)
                                                         for n in values}))
    budget = {name: GyroUncertainty(type_a[name], tuple(TypeB(label, sigma, unit, sensitivity[name])
                                                        for label, sigma, unit, sensitivity in sources))
              for name in values}
    params = from_flat(values, with_gs=True)
    note = ("type A from the residuals; type B: the accelerometer filter's clock offset, drift and angle zero "
            "dlambda2 the gyro's reference rate is taken with")
    ordered = {name: budget[name] for name in flat(params)}
    result = GyroResult(METHOD_NAME, params, ordered, run.meta.output_unit, note, run.duration_s, run.samples)
    return DynamicGyroCalibration(result, live.track)
