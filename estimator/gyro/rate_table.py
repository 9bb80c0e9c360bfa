"""The static rate-table method: constant-rate turns of each axis in both senses, and the classic
least squares for Kg, B, Mg (and Gs where the plan's positions separate it), METHOD.md section 11.

The fit takes every sample: G_i = Kg_i (m_i . omega) + Kg_i (Gs_i . f) + B_i is linear in
a_i = Kg_i m_i, c_i = Kg_i Gs_i and B_i, with omega the angle sensors' reference rate plus Earth's
and f the specific force the readings give (gravity and the centripetal term of the nominal lever
arm: a Gs of 0.05 (deg/s)/g turns the ramps' 6 mg of tangential term into 3e-4 deg/s, ignored).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..limits import StandLimits
from ..model import ARCMIN, AXES, DEG, gravity_in_platter, kinematic_acceleration
from ..trajectory import Motion, smoothstep5
from .model import DEFAULT_WINDOW_S, EARTH_RATE_DPS, angle_rates, earth_rate_dps
from .results import GS_NAMES, GyroResult, GyroUncertainty, TypeB, flat, from_flat
from .runfile import GyroRun

METHOD_NAME = "rate-table"
SMOOTHSTEP_PEAK_SLOPE = 1.875        # max of smoothstep5's derivative
SMOOTHSTEP_PEAK_CURVATURE = 5.7735   # max of its second derivative (10/sqrt(3))
GS_CONDITION_LIMIT = 1e6             # past this the design cannot tell Gs from the bias and rates
# Where Mg's off-diagonal element (row, column) is in the angles, and its sign (estimator/model.py's M).
OFF_DIAGONAL = {(0, 1): ("alpha_y", -1), (0, 2): ("beta_z", 1), (1, 0): ("alpha_x", 1), (1, 2): ("gamma_z", -1),
                (2, 0): ("beta_x", -1), (2, 1): ("gamma_y", 1)}


@dataclass(frozen=True)
class RateSegment:
    """Turn `axis` (1 outer, 2 inner) at rate_dps for turn_s with the other axis at other_deg."""

    axis: int
    rate_dps: float
    turn_s: float
    other_deg: float


@dataclass(frozen=True)
class RateTablePlan:
    """Still, then per segment: move the other axis, ramp up, turn at constant rate, ramp down."""

    segments: tuple[RateSegment, ...]
    ramp_s: float
    move_s: float
    still_s: float = 10.0

    @classmethod
    def standard(cls, limits: StandLimits, rates_dps: Sequence[float] = (20.0, 60.0), turn_s: float = 12.0,
                 still_s: float = 10.0) -> RateTablePlan:
        """Each axis at each rate in both senses: the platter at lambda1 = 0 and 180 deg (gravity along
        +-x separates Gs's x column from the bias), the outer axis at lambda2 = 0 and 90 deg."""
        peak = max(abs(r) for r in rates_dps)
        if peak * DEG > limits.peak_rate_rad_s:
            raise InputError(f"rate-table plan: {peak:g} deg/s exceeds the stand's "
                             f"{np.degrees(limits.peak_rate_rad_s):.1f} deg/s; name lower rates")
        ramp_s = SMOOTHSTEP_PEAK_SLOPE * peak * DEG / limits.peak_acc_rad_s2
        move_s = float(np.sqrt(SMOOTHSTEP_PEAK_CURVATURE * np.pi / limits.peak_acc_rad_s2))
        segments = tuple(RateSegment(axis, sense * rate, turn_s, other)
                         for axis, others in ((2, (0.0, 180.0)), (1, (0.0, 90.0))) for other in others
                         for rate in rates_dps for sense in (1, -1))
        plan = cls(segments, ramp_s * 1.01, move_s * 1.01, still_s)
        problems = limits.violations(plan)
        if problems:
            raise InputError(f"rate-table plan: {'; '.join(problems)}")
        return plan

    @property
    def segment_s(self) -> float:
        return self.move_s + 2 * self.ramp_s

    @property
    def duration_s(self) -> float:
        return self.still_s + sum(self.segment_s + s.turn_s for s in self.segments)

    def evaluate(self, t: np.ndarray) -> Motion:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        angle, rate, acc = (np.zeros((len(t), 2)) for _ in range(3))
        start, position = self.still_s, np.zeros(2)
        for segment in self.segments:
            turning, other = segment.axis - 1, 2 - segment.axis
            r = segment.rate_dps * DEG
            target = segment.other_deg * DEG
            phases: list[tuple[float, Callable[[np.ndarray], tuple[np.ndarray, ...]], int]] = [
                (self.move_s, _quintic(target - position[other], self.move_s), other),
                (self.ramp_s, _ramp(r, self.ramp_s, up=True), turning),
                (segment.turn_s, _constant(r, segment.turn_s), turning),
                (self.ramp_s, _ramp(r, self.ramp_s, up=False), turning)]
            for length, law, axis in phases:
                inside = (t >= start) & (t < start + length)
                a, v, w = law((t[inside] - start) / length)
                angle[inside] = position
                angle[inside, axis] += a
                rate[inside, axis], acc[inside, axis] = v, w
                position[axis] += law(np.ones(1))[0][0]
                start += length
        angle[t >= start] = position
        return Motion(t, angle, rate, acc)


def _quintic(delta: float, length: float) -> Callable[[np.ndarray], tuple[np.ndarray, ...]]:
    def law(u: np.ndarray) -> tuple[np.ndarray, ...]:
        s, ds, dds = smoothstep5(u)
        return delta * s, delta * ds / length, delta * dds / length**2
    return law


def _constant(rate: float, length: float) -> Callable[[np.ndarray], tuple[np.ndarray, ...]]:
    def law(u: np.ndarray) -> tuple[np.ndarray, ...]:
        return rate * length * u, np.full_like(u, rate), np.zeros_like(u)
    return law


def _ramp(rate: float, length: float, up: bool) -> Callable[[np.ndarray], tuple[np.ndarray, ...]]:
    """The rate along smoothstep5 from 0 to `rate` (or back); the angle is its integral."""
    def law(u: np.ndarray) -> tuple[np.ndarray, ...]:
        s, ds, _ = smoothstep5(u)
        integral = 2.5 * u**4 - 3 * u**5 + u**6          # of smoothstep5 from 0 to u
        if up:
            return rate * length * integral, rate * s, rate * ds / length
        return rate * length * (u - integral), rate * (1 - s), -rate * ds / length
    return law


@dataclass(frozen=True)
class _Inputs:
    omega: np.ndarray   # deg/s, (n, 3): the stand's rate and Earth's
    f: np.ndarray       # g, (n, 3)
    gyro: np.ndarray


def _inputs(imu: GyroRun, rates: np.ndarray, angles: np.ndarray) -> _Inputs:
    assert imu.gyro is not None
    lambda1, lambda2 = angles[:, 0], angles[:, 1]
    w = np.stack([rates[:, 1], np.cos(lambda2) * rates[:, 0], -np.sin(lambda2) * rates[:, 0]], axis=1)
    meta = imu.run.meta
    f = gravity_in_platter(lambda1, lambda2) + kinematic_acceleration(
        np.asarray(meta.R_nominal_mm) / 1e3, w, np.zeros_like(w)) / meta.g_mps2
    return _Inputs(np.degrees(w) + earth_rate_dps(imu.site, lambda1, lambda2), f, imu.gyro)


def _design(inputs: _Inputs, with_gs: bool) -> np.ndarray:
    columns = [inputs.omega, *([inputs.f] if with_gs else []), np.ones((len(inputs.omega), 1))]
    return np.hstack(columns)


def _fit(inputs: _Inputs, with_gs: bool) -> tuple[dict[str, float], dict[str, float]]:
    """The parameters and their type-A sigmas: per axis linear least squares, then the delta method."""
    x = _design(inputs, with_gs)
    values: dict[str, float] = {}
    sigmas: dict[str, float] = {}
    for i, a in enumerate(AXES):
        coef, *_ = np.linalg.lstsq(x, inputs.gyro[:, i], rcond=None)
        residual = inputs.gyro[:, i] - x @ coef
        cov = residual @ residual / (len(x) - x.shape[1]) * np.linalg.inv(x.T @ x)
        kg = coef[i]
        names = [f"Kg_{a}"] + [OFF_DIAGONAL[(i, j)][0] for j in range(3) if j != i]
        names += [GS_NAMES[3 * i + j] for j in range(3)] if with_gs else []
        names.append(f"B_{a}")
        # Each value and its gradient in the coefficients: Kg = a_ii, angle = sign a_ij / a_ii (arcmin),
        # Gs_ij = c_ij / a_ii, B = the constant.
        gradients, results = [], []
        for k in [i] + [j for j in range(3) if j != i] + ([3, 4, 5] if with_gs else []) + [x.shape[1] - 1]:
            grad = np.zeros(x.shape[1])
            if k == i or k == x.shape[1] - 1:
                grad[k] = 1.0
                results.append(coef[k])
            else:
                scale = OFF_DIAGONAL[(i, k)][1] / ARCMIN if k < 3 else 1.0
                results.append(scale * coef[k] / kg)
                grad[k], grad[i] = scale / kg, -scale * coef[k] / kg**2
            gradients.append(grad)
        for name, value, grad in zip(names, results, gradients):
            values[name], sigmas[name] = float(value), float(np.sqrt(grad @ cov @ grad))
    return values, sigmas


def separates_gs(inputs: _Inputs) -> bool:
    """Whether the run's positions tell Gs from the bias and the rates (the design's columns, scaled)."""
    x = _design(inputs, with_gs=True)
    x = x / np.linalg.norm(x, axis=0)
    return bool(np.linalg.cond(x) < GS_CONDITION_LIMIT)


def calibrate_rate_table(imu: GyroRun, window_s: float = DEFAULT_WINDOW_S,
                         with_g_sensitivity: bool | None = None) -> GyroResult:
    """The classic rate-table fit on a run with gyro columns and angle readings.

    with_g_sensitivity None: Gs where the run separates it. The budget's type-B sources: the angle
    sensors' zeros (arcmin; they turn the reference rate between the platter's y and z), their
    readings' error on the reference rate's scale (ppm), and, without a site, Earth's rate (deg/s).
    """
    run = imu.run
    if imu.gyro is None or run.angles_rad is None:
        raise InputError("the rate-table method needs a run with gyro columns (gx_, gy_, gz_) and angle readings")
    rates = angle_rates(run.t, run.angles_rad, window_s)
    inputs = _inputs(imu, rates, run.angles_rad)
    with_gs = separates_gs(inputs) if with_g_sensitivity is None else with_g_sensitivity
    values, type_a = _fit(inputs, with_gs)

    def response(angles: np.ndarray, scaled_rates: np.ndarray) -> dict[str, float]:
        return _fit(_inputs(imu, scaled_rates, angles), with_gs)[0]

    accuracy = run.meta.stand_accuracy()
    sources: list[tuple[str, float, str, dict[str, float]]] = []
    for axis in (0, 1):
        moved = run.angles_rad.copy()
        moved[:, axis] += ARCMIN
        sources.append((f"angle zero dlambda{axis + 1}", accuracy.angle_zero_arcmin, "arcmin", response(moved, rates)))
    for axis in (0, 1):
        turn_arcmin = float(np.sum(np.abs(np.diff(np.unwrap(run.angles_rad[:, axis]))))) / ARCMIN
        scaled = rates.copy()
        scaled[:, axis] *= 1 + 1e-6
        scale_ppm = np.sqrt(2) * accuracy.angle_sensor_sigma_arcmin / max(turn_arcmin, 1e-12) * 1e6
        sources.append((f"angle sensor rate lambda{axis + 1}", scale_ppm, "ppm", response(run.angles_rad, scaled)))
    budget = {name: GyroUncertainty(type_a[name], tuple(
        TypeB(source, sigma, unit, moved_values[name] - values[name]) for source, sigma, unit, moved_values in sources))
        for name in values}
    note = "type A from the residuals; type B: the angle sensors' zeros and the readings' error on the rates"
    if imu.site is None:
        for a, kg in zip(AXES, (values[f"Kg_{a}"] for a in AXES)):
            # Earth's rate, unknown in direction: its 1-sigma on each axis is Omega_E / sqrt(3).
            earth = TypeB("Earth's rate (no site)", EARTH_RATE_DPS / np.sqrt(3), "deg/s", kg)
            budget[f"B_{a}"] = GyroUncertainty(budget[f"B_{a}"].type_a, (*budget[f"B_{a}"].type_b, earth))
        note += f"; no site: Earth's rate left out, a bias error of up to {EARTH_RATE_DPS:.4f} deg/s"
    params = from_flat(values, with_gs)
    ordered = {name: budget[name] for name in flat(params)}
    return GyroResult(METHOD_NAME, params, ordered, run.meta.output_unit, note, run.duration_s, run.samples)

