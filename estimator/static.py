"""The standard (static) method: linear least squares over the dwell positions.

Each dwell's mean output is modelled with the gravity direction computed from the angle
readings on a level stand (estimator.model.gravity_in_platter):

    W_i = a_i . f + W0_i + sum_j c_ij f_i f_j,    a_i = K_i m_i (row i of diag(K) M),  c_ij = K_i K_ij

one independent fit per axis. A nonlinear term enters only where the plan excites it
(its column is not a combination of the others), else K_ij is null. The fit is the
per-sample least squares done on sufficient statistics: weights are the dwells' sample
counts and the residual variance includes the scatter within each dwell, so the sigmas
rest on all samples: that is type A. Levelling errors are not observable here and bias the
result (seed eq. 6; docs/static_scalar.md): they and the angle sensors' errors enter as
type B, propagated through this same fit for the plan run (METHOD.md section 10), unless
a dynamic run on the same stand measured them (`correction`), which takes them out.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .budget import SEED_K_T_MG_PER_C
from .dwell import (
    CalibrationInputError,
    Dwell,
    DwellStatistics,
    dwell_records,
    dwell_statistics,
    find_dwells,
    require_positions,
)
from .levelling import STAND_NAMES, StandCorrection
from .model import ARCMIN, AXES, MISALIGNMENT_NAMES, gravity_in_platter
from .plausibility import check_fit_residuals, output_noise
from .results import CalibrationResult, ParameterSet, nominal_extra
from .runfile import RunData
from .uncertainty import ParameterUncertainty, StandAccuracy, TypeBSource, UncertaintyBudget, UncertaintyInputError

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


def _fit_axis(f: np.ndarray, y: np.ndarray, counts: np.ndarray, within_ss: float, axis: int, nonlinearity: bool,
              forced: list[int] | None = None) -> tuple[np.ndarray, np.ndarray, list[int], np.ndarray]:
    """Weighted LS of one axis; returns parameters, their covariance and the nonlinear columns used.
    forced: the nonlinear columns to use (a perturbed re-fit keeps the model of the first)."""
    X = np.column_stack([f, np.ones(len(f))])
    used = []
    if forced is not None:
        for j in forced:
            X = np.column_stack([X, f[:, axis] * f[:, j]])
        used = list(forced)
    elif nonlinearity:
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


@dataclass(frozen=True)
class _Fit:
    values: ParameterSet
    type_a: ParameterSet
    used: list[list[int]]
    rms_mg: list[float]
    residual: np.ndarray  # (dwells, 3): each dwell mean's misfit, output units


def _angles_of(matrix: np.ndarray) -> dict[str, float]:
    return {n: float(ANGLE_IN_M[n][2] * matrix[ANGLE_IN_M[n][0], ANGLE_IN_M[n][1]] / ARCMIN)
            for n in MISALIGNMENT_NAMES}


def _fit(f: np.ndarray, stats: DwellStatistics, nonlinearity: bool, forced: list[list[int]] | None = None) -> _Fit:
    """All three axes on the specific force f (g) of each dwell."""
    K, W0, sK, sW0 = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    m, sm = np.eye(3), np.zeros((3, 3))
    nl: list[list[float | None]] = [[None] * 3 for _ in range(3)]
    snl: list[list[float | None]] = [[None] * 3 for _ in range(3)]
    rms: list[float] = []
    used_all: list[list[int]] = []
    residuals = []
    for i in range(3):
        theta, cov, used, residual = _fit_axis(f, stats.mean[:, i], stats.count, stats.within_ss[i], i, nonlinearity,
                                               None if forced is None else forced[i])
        values, vcov = _decompose(theta, cov, i)
        sig = np.sqrt(np.diag(vcov))
        K[i], sK[i], W0[i], sW0[i] = values[i], sig[i], values[3], sig[3]
        for j in range(3):
            if j != i:
                m[i, j], sm[i, j] = values[j], sig[j]
        for k, j in enumerate(used):
            nl[i][j], snl[i][j] = float(values[4 + k]), float(sig[4 + k])
        rms.append(float(np.sqrt(np.mean(residual**2)) / K[i] * 1e3))
        used_all.append(used)
        residuals.append(residual)
    any_nl = any(v is not None for row in nl for v in row)
    values = ParameterSet(tuple(map(float, K)), tuple(map(float, W0)), _angles_of(m),
                          tuple(map(tuple, nl)) if any_nl else None)
    sigma = ParameterSet(tuple(map(float, sK)), tuple(map(float, sW0)),
                         {n: abs(v) for n, v in _angles_of(sm).items()},
                         tuple(map(tuple, snl)) if any_nl else None)
    return _Fit(values, sigma, used_all, rms, np.column_stack(residuals))


class _Model:
    """The fitted parameters as a function of the angles the fit assumes: readings plus the
    stand's errors (dpsi, dtheta_c, dlambda2), which give the sensitivities of type B.
    fit: the specific force of each dwell (g) to the flat values of `names`."""

    def __init__(self, readings: np.ndarray, names: list[str], fit: Callable[[np.ndarray], Mapping[str, float | None]],
                 stand_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        self.readings, self.names, self.fit, self.stand = readings, names, fit, np.asarray(stand_rad, float)

    def flat(self, readings: np.ndarray | None = None, stand: np.ndarray | None = None) -> np.ndarray:
        r = self.readings if readings is None else readings
        dpsi, dtheta_c, dlambda2 = self.stand if stand is None else stand
        values = self.fit(gravity_in_platter(r[:, 0], r[:, 1] + dlambda2, dpsi, dtheta_c))
        return np.array([values[n] for n in self.names])

    def stand_jacobian(self) -> np.ndarray:
        """d parameter / d (dpsi, dtheta_c, dlambda2), parameter unit per arcmin; central differences."""
        cols = []
        for k in range(3):
            step = np.zeros(3)
            step[k] = _STEP_ARCMIN * ARCMIN
            cols.append((self.flat(stand=self.stand + step) - self.flat(stand=self.stand - step)) / (2 * _STEP_ARCMIN))
        return np.column_stack(cols)

    def zero_jacobian(self) -> np.ndarray:
        """d parameter / d each angle sensor's zero, (parameters, 2) per arcmin: that axis's readings
        moved by the same amount at every position (METHOD.md section 10)."""
        cols = []
        for axis in range(self.readings.shape[1]):
            step = np.zeros_like(self.readings)
            step[:, axis] = _STEP_ARCMIN * ARCMIN
            cols.append(self._readings_difference(step))
        return np.column_stack(cols)

    def readings_jacobian(self) -> np.ndarray:
        """d parameter / d each position's two readings, (parameters, 2 x positions), per arcmin."""
        cols = []
        for index in np.ndindex(self.readings.shape):
            step = np.zeros_like(self.readings)
            step[index] = _STEP_ARCMIN * ARCMIN
            cols.append(self._readings_difference(step))
        return np.column_stack(cols)

    def _readings_difference(self, step: np.ndarray) -> np.ndarray:
        """d parameter per arcmin of the readings moved by `step` (rad); central difference."""
        difference: np.ndarray = ((self.flat(self.readings + step) - self.flat(self.readings - step))
                                  / (2 * _STEP_ARCMIN))
        return difference


_STEP_ARCMIN = 1.0  # the model is smooth on this scale; the sensitivities change by < 1e-6 relative


def _stated_sources(stand_J: np.ndarray, zero_J: np.ndarray, accuracy: StandAccuracy,
                    levelling: float) -> tuple[TypeBSource, ...]:
    """One parameter's levelling and zero sources at the stated sigmas, each independent."""
    return (TypeBSource("levelling dpsi", levelling, float(stand_J[0])),
            TypeBSource("levelling dtheta", levelling, float(stand_J[1])),
            *(TypeBSource(f"angle zero dlambda{k + 1}", accuracy.angle_zero_arcmin, float(zero_J[k]))
              for k in range(2)))


def _corrected_sources(stand_J: np.ndarray, correction: StandCorrection) -> tuple[tuple[TypeBSource, ...], float]:
    """One parameter's sources from the dynamic run's stand errors, and their correlation term."""
    cov = correction.covariance_arcmin2
    sources = tuple(TypeBSource(f"{n} from the {correction.source}", float(np.sqrt(cov[k, k])), float(stand_J[k]))
                    for k, n in enumerate(STAND_NAMES))
    return sources, float(stand_J @ cov @ stand_J) - sum(s.contribution**2 for s in sources)


def _budget(model: _Model, type_a: dict[str, float | None], accuracy: StandAccuracy,
            correction: StandCorrection | None, found_misleveled: float | None) -> UncertaintyBudget:
    """Type A from the fit; type B: levelling and the angle sensors' zeros (or the dynamic run's
    stand errors, which hold the zeros) and each position's angle readings, propagated through
    the model for the plan run. found_misleveled: the level reading (arcmin) where it exceeds the spec."""
    stand_J, reading_J = model.stand_jacobian(), model.readings_jacobian()
    zero_J = model.zero_jacobian() if correction is None else None
    levelling = accuracy.levelling_sigma_arcmin if found_misleveled is None else found_misleveled
    parameters = {}
    for row, name in enumerate(model.names):
        sensor = TypeBSource("angle sensors, each position", accuracy.angle_sensor_sigma_arcmin,
                             float(np.linalg.norm(reading_J[row])))
        if correction is None:
            assert zero_J is not None
            stand_sources, correlated = _stated_sources(stand_J[row], zero_J[row], accuracy, levelling), 0.0
        else:
            stand_sources, correlated = _corrected_sources(stand_J[row], correction)
        parameters[name] = ParameterUncertainty(float(type_a[name] or 0.0), (*stand_sources, sensor), correlated)
    if correction is None:
        origin = "the sidecar's stand_accuracy" if accuracy.stated else "Table 2's: the sidecar states none"
        note = (f"type B: the stand's levelling {accuracy.levelling_sigma_arcmin:g}', the angle sensors' zeros "
                f"{accuracy.angle_zero_arcmin:g}' (one error at every position) and their readings "
                f"{accuracy.angle_sensor_sigma_arcmin:g}' each (1-sigma, {origin}); dpsi and dlambda2's zero are taken "
                "as independent, as stated: the fit does not use the level reading, so it does not narrow them")
        if found_misleveled is not None:
            note += (f"; the level reading found the stand {found_misleveled:.1f}' off level, beyond what that spec "
                     f"gives it, so the levelling is taken as {found_misleveled:.1f}' about both axes")
    else:
        note = (f"type B: the stand's errors as the {correction.source} estimated them (with their covariance; "
                "its delta_theta_c and delta_lambda2 hold the angle sensors' zeros, the same on this stand) and "
                f"the angle readings {accuracy.angle_sensor_sigma_arcmin:g}' each")
    return UncertaintyBudget(parameters, note)


THERMAL_SOURCE = "temperature between dwells"


def _with_thermal_source(budget: UncertaintyBudget, names: list[str], fit: Callable[[DwellStatistics], np.ndarray],
                         stats: DwellStatistics, dwell_temp_C: np.ndarray, K_nominal: np.ndarray) -> UncertaintyBudget:
    """The biases' drift between dwells as type B: each axis's dwell means moved by k_T (T_dwell - T_mean)
    with k_T's 1-sigma the seed's slope (stated; the axes' slopes independent). fit: the flat values
    of `names` from the dwells' statistics."""
    reference = float(np.average(dwell_temp_C, weights=stats.count))
    at_rest = fit(stats)
    columns = []
    for axis in range(3):
        shift = np.zeros_like(stats.mean)
        shift[:, axis] = (dwell_temp_C - reference) * K_nominal[axis] * 1e-3    # 1 mg/degC in output units
        columns.append(fit(replace(stats, mean=stats.mean + shift)) - at_rest)
    sensitivity = np.linalg.norm(np.column_stack(columns), axis=1)            # per mg/degC
    parameters = {name: replace(part, type_b=(*part.type_b, TypeBSource(
                      THERMAL_SOURCE, SEED_K_T_MG_PER_C, float(sensitivity[names.index(name)]), "mg/degC")))
                  for name, part in budget.parameters.items()}
    span = float(np.ptp(dwell_temp_C))
    note = (f"{budget.note}; the dwells' measured temperatures span {span:.3g} degC: each axis's bias drifts "
            f"between them by k_T (T_dwell - {reference:.2f} degC) with k_T's 1-sigma the seed's "
            f"{SEED_K_T_MG_PER_C:g} mg/degC (stated, not estimated here); W0 is at {reference:.2f} degC")
    return UncertaintyBudget(parameters, note)


def _dwell_inputs(run: RunData, first_samples: int | None, detection: dict[str, Any],
                  needed: int) -> tuple[StandAccuracy, list[Dwell], DwellStatistics, np.ndarray]:
    """The stand's stated accuracy, the dwells, their output statistics and mean angle readings."""
    if run.angles_rad is None:
        raise CalibrationInputError("the static method needs the stand's angle readings and this run has none; "
                                    "use the scalar method for free-hand data")
    try:
        accuracy = run.meta.stand_accuracy()
    except UncertaintyInputError as exc:
        raise CalibrationInputError(str(exc)) from None
    dwells = find_dwells(run, detector="angles", **detection)
    require_positions(dwells, needed, "static")
    stats = dwell_statistics(run.outputs, dwells, first_samples)
    return accuracy, dwells, stats, dwell_statistics(run.angles_rad, dwells, first_samples).mean


def calibrate_static(run: RunData, *, nonlinearity: bool = True, first_samples: int | None = None,
                     correction: StandCorrection | None = None, **detection: Any) -> CalibrationResult:
    """The standard method on a run with angle readings. detection: options of find_dwells.
    correction: the stand's errors from a dynamic run on the same stand, taken out of the fit."""
    accuracy, dwells, stats, readings = _dwell_inputs(run, first_samples, detection, MIN_POSITIONS)
    dpsi, dtheta_c, dlambda2 = (0.0, 0.0, 0.0) if correction is None else correction.values_arcmin
    stand = (dpsi * ARCMIN, dtheta_c * ARCMIN, dlambda2 * ARCMIN)
    level = gravity_in_platter(readings[:, 0], readings[:, 1] + stand[2], stand[0], stand[1])
    fit = _fit(level, stats, nonlinearity)
    K_nominal = np.asarray(run.meta.nominal().K)
    misfit = check_fit_residuals(fit.residual / K_nominal, output_noise(run.outputs) / K_nominal, dwells,
                                 stats.count, [f"the {a} output" for a in AXES])
    names = [n for n, v in fit.values.flat().items() if v is not None]
    model = _Model(readings, names, lambda f: _fit(f, stats, False, fit.used).values.flat(), stand)
    budget = _budget(model, fit.type_a.flat(), accuracy, correction, accuracy.contradicted_by(run.meta.level_check))
    if run.temp_C is not None:
        dwell_temp = dwell_statistics(run.temp_C[:, None], dwells, first_samples).mean[:, 0]
        def refit(shifted: DwellStatistics) -> np.ndarray:
            flat = _fit(level, shifted, False, fit.used).values.flat()
            return np.array([flat[n] for n in names])
        budget = _with_thermal_source(budget, names, refit, stats, dwell_temp, K_nominal)
    sigma = fit.type_a.with_flat(budget.combined())

    extra = nominal_extra(run.meta.nominal())
    extra.update({"dwells": dwell_records(dwells), "dwell_residual_rms_mg": fit.rms_mg})
    if correction is None:
        notes = (f"{len(dwells)} dwell positions; stand assumed level: its levelling errors bias W0 and the angles "
                 "and are in the uncertainty as type B", *misfit)
    else:
        extra["levelling_from"] = {"source": correction.source, "stand_arcmin": dict(zip(STAND_NAMES,
                                                                                         correction.values_arcmin))}
        notes = (f"{len(dwells)} dwell positions; corrected for the stand's errors from the {correction.source}: "
                 + ", ".join(f"{n} {v:+.2f}'" for n, v in zip(STAND_NAMES, correction.values_arcmin)), *misfit)
    return CalibrationResult("static", fit.values, sigma, run.duration_s, run.samples, extra=extra, notes=notes,
                             uncertainty_budget=budget)


# Directions of the regressors weaker than this fraction of the strongest are not excited: a
# position's few arcsec of angle noise must not make an axis it never turned look observed.
EXCITED_FRACTION = 1e-3
_ANGLE_AT = {(row, col): (name, sign) for name, (row, col, sign) in ANGLE_IN_M.items()}


@dataclass(frozen=True)
class DeterminedSoFar:
    """What the dwells so far determine of the static model before all of it is: value and u
    (type A and B, as calibrate_static states them) by ParameterSet.flat() name."""

    positions: int
    values: dict[str, float]
    sigma: dict[str, float]


def _fit_determined(f: np.ndarray, stats: DwellStatistics,
                    ranks: list[int] | None = None) -> tuple[dict[str, float], dict[str, float], list[int]]:
    """Per axis the model W_i = a_i . f + W0_i + c_ii f_i^2 (the axis's own second-order term, which
    one orientation of the axis cannot tell from its scale factor); of its parameters those the
    dwells determine (e_k in the row space of the regressors: an estimable function), as W0_i,
    K_i = a_ii and the angles m_ij = a_ij / K_i, with type A sigmas. ranks: the directions to keep
    per axis (a perturbed re-fit keeps those of the first)."""
    values: dict[str, float] = {}
    sigma: dict[str, float] = {}
    kept = []
    for i, axis in enumerate(AXES):
        X = np.column_stack([f, np.ones(len(f)), f[:, i] ** 2])
        _, s, vt = np.linalg.svd(X * np.sqrt(stats.count)[:, None], full_matrices=False)
        rank = int(np.sum(s > EXCITED_FRACTION * s[0])) if ranks is None else ranks[i]
        kept.append(rank)
        basis = vt[:rank]
        determined = np.einsum("rk,rk->k", basis, basis) > 1 - 1e-6  # the projector's diagonal
        normal_inverse = basis.T @ np.diag(s[:rank] ** -2.0) @ basis  # a generalised inverse of X' W X
        y = stats.mean[:, i]
        theta = normal_inverse @ (X * stats.count[:, None]).T @ y
        dof = int(stats.count.sum()) - rank
        cov = (stats.within_ss[i] + float(stats.count @ (y - X @ theta) ** 2)) / dof * normal_inverse
        if determined[3]:
            values[f"W0_{axis}"], sigma[f"W0_{axis}"] = float(theta[3]), float(np.sqrt(cov[3, 3]))
        if not determined[i]:
            continue
        K = theta[i]
        values[f"K_{axis}"], sigma[f"K_{axis}"] = float(K), float(np.sqrt(cov[i, i]))
        for j in np.flatnonzero(determined[:3]):
            if j == i:
                continue
            name, sign = _ANGLE_AT[(i, int(j))]
            gradient = np.zeros(len(theta))
            gradient[j], gradient[i] = 1.0 / K, -theta[j] / K**2
            values[name] = float(sign * theta[j] / K / ARCMIN)
            sigma[name] = float(np.sqrt(gradient @ cov @ gradient) / ARCMIN)
    return values, sigma, kept


def static_so_far(run: RunData, *, first_samples: int | None = None, **detection: Any) -> DeterminedSoFar:
    """The static method on fewer positions than calibrate_static needs (its live estimate
    before the sixth): what is already determined, e.g. after +x and -x K_x and the biases of
    y and z, after +y and -y too K_y, W0_x and the angles between x and y. Nothing while
    nothing is."""
    accuracy, dwells, stats, readings = _dwell_inputs(run, first_samples, detection, 1)
    values, type_a, ranks = _fit_determined(gravity_in_platter(readings[:, 0], readings[:, 1]), stats)
    if not values:
        return DeterminedSoFar(len(dwells), {}, {})
    model = _Model(readings, list(values), lambda f: _fit_determined(f, stats, ranks)[0])
    budget = _budget(model, dict(type_a), accuracy, None, accuracy.contradicted_by(run.meta.level_check))
    return DeterminedSoFar(len(dwells), values, budget.combined())
