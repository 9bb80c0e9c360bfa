"""The scalar method: only |f| = 1 g at every dwell, so no stand (or no levelling) is needed.

Nonlinear least squares (scipy, Levenberg-Marquardt, analytic Jacobian) of

    | A^-1 (W_k - W0) | = 1,     A = diag(K) M,   over the dwell means W_k.

A rotation of the triad's frame leaves every |f| unchanged, so three of M's six angles
are not observable. Convention (docs/static_scalar.md): the x sensitive axis defines the
frame's x axis and the y sensitive axis lies in its x-y plane, i.e. A is lower
triangular: alpha_y = beta_z = gamma_z = 0 (reported null); alpha_x, beta_x, gamma_y are
estimated. Each residual is weighted by the standard error of its dwell mean projected on
the gravity direction and the dwells' scatter floor beyond white noise (measured robustly,
plausibility.screen_dwells); dwells that miss the fit by far more than both are dropped as
not still, and the result says which and why. Sigmas come from the Jacobian at the solution,
scaled up by the residual only when the misfit is significant (chi^2 above its 99 % point).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares
from scipy.stats import chi2 as chi2_dist

from .dwell import (
    FREE_HAND_MIN_DWELL_S,
    CalibrationInputError,
    Dwell,
    DwellStatistics,
    MovingVariance,
    angle_detection_defaults,
    dwell_records,
    dwell_statistics,
    dwells_from_angles,
    require_positions,
)
from .model import ARCMIN
from .nominal import Nominal
from .plausibility import SCREEN_Z, DwellScreen, check_fit_residuals, output_noise, screen_dwells
from .results import CalibrationResult, nominal_extra
from .runfile import RunData
from .triad_frame import parameter_set
from .uncertainty import UncertaintyBudget

MIN_POSITIONS = 10  # nine parameters and at least one degree of freedom to check the fit
SCALAR_ANGLES = ("alpha_x", "beta_x", "gamma_y")
# |f| = 1 g needs no stand: neither its levelling nor its angle sensors enter the scalar fit.
SCALAR_BUDGET_NOTE = ("type A only: the scalar fit (|f| = 1 g) uses neither the stand's levelling nor its angle "
                      "sensors; a misfit significant at 99 % scales it")
THRESHOLD_SWEEP = tuple(range(2, 11))  # imu_tk's multipliers of the initial still variance
SCREEN_PASSES = 8  # fit, screen, refit: settles in two or three


def _triangular(p: np.ndarray) -> np.ndarray:
    """A = diag(K) M for p = (K_x, K_y, K_z, alpha_x, beta_x, gamma_y, W0...)."""
    kx, ky, kz, ax, bx, gy = p[:6]
    return np.array([[kx, 0.0, 0.0], [ky * ax, ky, 0.0], [-kz * bx, kz * gy, kz]])


def _model(p: np.ndarray,
           means: np.ndarray) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """|A^-1 (W - W0)| - 1 per dwell, its Jacobian in p, and u = A^-T n (the gradient in W)."""
    A_inv = np.linalg.inv(_triangular(p))  # 3 x 3: cheaper than a triangular solve per call
    v = (means - p[6:9]) @ A_inv.T
    norm = np.linalg.norm(v, axis=1)
    u = (v / norm[:, None]) @ A_inv
    g = -u[:, :, None] * v[:, None, :]  # d|v| / dA_ij
    kx, ky, kz, ax, bx, gy = p[:6]
    J = np.column_stack([
        g[:, 0, 0], g[:, 1, 0] * ax + g[:, 1, 1], -g[:, 2, 0] * bx + g[:, 2, 1] * gy + g[:, 2, 2],
        g[:, 1, 0] * ky, -g[:, 2, 0] * kz, g[:, 2, 1] * kz, -u])
    return norm - 1.0, J, u


def _projected_sigma(p: np.ndarray, stats: DwellStatistics) -> np.ndarray:
    _, _, u = _model(p, stats.mean)
    sigma: np.ndarray = np.sqrt(np.einsum("ki,kij,kj->k", u, stats.mean_cov, u))
    return sigma


def _initial_guess(means: np.ndarray, nominal: Nominal) -> np.ndarray:
    """An axis-aligned ellipsoid through the means (linear LS), else the nominal values."""
    centre, scale = means.mean(axis=0), np.ptp(means, axis=0) / 2
    if (scale > 0).all() and len(means) >= 6:
        x = (means - centre) / scale
        coef, *_ = np.linalg.lstsq(np.hstack([x**2, x]), np.ones(len(x)), rcond=None)
        u, v = coef[:3], coef[3:]
        if (u > 0).all():
            c = -v / (2 * u)
            rho = 1.0 + float(u @ c**2)
            return np.concatenate([scale * np.sqrt(rho / u), np.zeros(3), centre + scale * c])
    return np.concatenate([nominal.K, np.zeros(3), nominal.W0])


def _fit(stats: DwellStatistics, p0: np.ndarray, floor_g: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two weighted passes: weights from the starting point, then from the first solution."""
    p = p0
    def fun(q: np.ndarray, sigma: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        return _model(q, stats.mean)[0] / sigma

    def jac(q: np.ndarray, sigma: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        return _model(q, stats.mean)[1] / sigma[:, None]

    for _ in range(2):
        sigma = np.maximum(np.hypot(_projected_sigma(p, stats), floor_g), 1e-12)
        p = least_squares(fun, p, jac=jac, method="lm", x_scale="jac", args=(sigma,)).x
    r, J, _ = _model(p, stats.mean)
    return p, r / sigma, J / sigma[:, None]


def _solve(stats: DwellStatistics, nominal: Nominal) -> tuple[np.ndarray, np.ndarray, float, int, DwellScreen]:
    """Fit, screen the dwells against the fit, refit on those kept, until the screen settles."""
    keep, floor, p0 = np.ones(len(stats.mean), bool), 0.0, _initial_guess(stats.mean, nominal)
    for _ in range(SCREEN_PASSES):
        p, rw, Jw = _fit(stats.subset(keep), p0, floor)
        misfit, J, _ = _model(p, stats.mean)
        sigma = _projected_sigma(p, stats)
        Jall = J / np.maximum(np.hypot(sigma, floor), 1e-12)[:, None]
        leverage = np.einsum("ki,ij,kj->k", Jall, np.linalg.pinv(Jw.T @ Jw), Jall)
        screen = screen_dwells(misfit, sigma, leverage, keep)
        settled = (screen.keep == keep).all() and np.isclose(screen.floor_g, floor, rtol=1e-3, atol=1e-12)
        if settled or screen.keep.sum() < MIN_POSITIONS:
            break
        keep, floor, p0 = screen.keep, screen.floor_g, p
    reasons = {k: v for k, v in screen.reasons.items() if not keep[k]}
    screen = DwellScreen(keep, floor, screen.misfit_g, screen.z, reasons)
    return p, Jw, float(rw @ rw), len(rw) - len(p), screen


def calibrate_scalar(run: RunData, *, detector: str = "auto", threshold_multiplier: float | None = None,
                     first_samples: int | None = None, min_dwell_s: float | None = None, init_still_s: float = 30.0,
                     window_samples: int = 101, trim_s: float = 1.0, tolerance_deg: float = 0.01,
                     settle_s: float | None = None) -> CalibrationResult:
    """The scalar method on any multi-position run, with or without angle readings.

    Dwells come from the angle readings where present ("auto"), else from the outputs'
    moving variance; without a threshold_multiplier the multipliers 2..10 are swept and
    the one whose fit has the smallest chi^2 per degree of freedom is kept (imu_tk keeps
    the smallest cost). Signal-based dwells lose trim_s at both ends, at most a fifth of each
    (imu_tk: 0), and are kept from 0.5 s (free-hand data); min_dwell_s and settle_s default as
    in dwell.find_dwells.
    first_samples: use only the first samples of each dwell.
    """
    if detector not in ("auto", "angles", "signal"):
        raise CalibrationInputError(f"unknown dwell detector {detector!r}; use auto, angles or signal")
    nominal = run.meta.nominal()
    candidates: list[tuple[float | None, list[Dwell]]]
    if run.angles_rad is not None and detector != "signal":
        plan_min_dwell_s, plan_settle_s = angle_detection_defaults(run)
        dwells = dwells_from_angles(run.t, run.angles_rad, tolerance_deg,
                                    plan_min_dwell_s if min_dwell_s is None else min_dwell_s,
                                    plan_settle_s if settle_s is None else settle_s)
        candidates = [(None, dwells)]
    elif detector == "angles":
        raise CalibrationInputError("the run has no angle readings; detect dwells from the signal instead")
    else:
        mv = MovingVariance(run.t, run.outputs, init_still_s, window_samples)
        rate = run.sample_rate_hz
        min_samples = max(int(round((FREE_HAND_MIN_DWELL_S if min_dwell_s is None else min_dwell_s) * rate)),
                          first_samples or 0)
        multipliers = THRESHOLD_SWEEP if threshold_multiplier is None else (threshold_multiplier,)
        candidates = [(m, mv.dwells(m, min_samples, int(round(trim_s * rate)))) for m in multipliers]

    best: tuple[float | None, list[Dwell], DwellStatistics, np.ndarray, np.ndarray, float, int, DwellScreen] | None
    best, best_score = None, np.inf
    for multiplier, found in candidates:
        if len(found) < MIN_POSITIONS:
            continue
        stats = dwell_statistics(run.outputs, found, first_samples)
        p, Jw, chi2, dof, screen = _solve(stats, nominal)
        # the dwells that determine the parameters best: the smallest generalised variance
        score = _log_det_cov(Jw, chi2, dof)
        if best is None or score < best_score:
            best_score = score
            best = (multiplier, found, stats, p, Jw, chi2, dof, screen)
    if best is None:
        require_positions(max((d for _, d in candidates), key=len), MIN_POSITIONS, "scalar")
    assert best is not None  # require_positions raised
    multiplier, found, stats, p, Jw, chi2, dof, screen = best
    dwells = [d for d, kept in zip(found, screen.keep) if kept]
    # singular values of the column-normalised Jacobian: about 0.6 or more for a 12-position plan,
    # below 1e-5 when the gravity directions lie in one plane
    if np.linalg.svd(Jw / np.linalg.norm(Jw, axis=0), compute_uv=False).min() < 1e-3:
        raise CalibrationInputError(f"the {len(dwells)} dwell positions do not determine the nine scalar "
                                    "parameters: the gravity directions must spread over the whole sphere")

    # |f|'s noise a sample is about one axis's: the RMS over the axes, in g
    noise_g = float(np.sqrt(np.mean(np.square(output_noise(run.outputs) / np.asarray(nominal.K)))))
    # every dwell found, dropped ones too: a dwell in another unit is refused, not dropped
    misfit = check_fit_residuals(_model(p, stats.mean)[0][:, None], np.array([noise_g]), found, stats.count, ["|f|"])
    cov = np.linalg.inv(Jw.T @ Jw)
    notes = [f"{len(dwells)} dwell positions"
             + ("" if multiplier is None else f" (threshold {multiplier:g} x the initial still variance)"),
             "frame: x sensitive axis is x, y sensitive axis in the x-y plane; alpha_y, beta_z, gamma_z not observable",
             *_screen_notes(found, screen), *misfit]
    if chi2 > chi2_dist.ppf(0.99, dof):
        cov *= chi2 / dof
        notes.append(f"misfit chi2/dof = {chi2 / dof:.2f} is significant; sigmas scaled by its square root")
    sig = np.sqrt(np.diag(cov))
    angle_values = {n: float(p[3 + k] / ARCMIN) for k, n in enumerate(SCALAR_ANGLES)}
    angle_sigmas = {n: float(sig[3 + k] / ARCMIN) for k, n in enumerate(SCALAR_ANGLES)}
    extra = nominal_extra(nominal)
    extra.update({"dwells": dwell_records(dwells), "dropped_dwells": _dropped_records(found, screen),
                  "scatter_floor_mg": screen.floor_g * 1e3, "chi2_per_dof": chi2 / dof,
                  "convention": "lower-triangular"})
    if multiplier is not None:
        extra["threshold_multiplier"] = multiplier
    sigma = parameter_set(sig[:3], sig[6:9], angle_sigmas)
    budget = UncertaintyBudget.type_a_only(sigma.flat(), SCALAR_BUDGET_NOTE)
    return CalibrationResult("scalar", parameter_set(p[:3], p[6:9], angle_values), sigma, run.duration_s,
                             run.samples, notes=tuple(notes), extra=extra, uncertainty_budget=budget)


def _log_det_cov(Jw: np.ndarray, chi2: float, dof: int) -> float:
    """log det of the parameters' covariance, scaled by a significant misfit as the result's is."""
    scale = chi2 / dof if chi2 > chi2_dist.ppf(0.99, dof) else 1.0
    return float(len(Jw.T) * np.log(scale) - np.linalg.slogdet(Jw.T @ Jw)[1])


def _dropped_records(found: list[Dwell], screen: DwellScreen) -> list[dict[str, Any]]:
    """The dropped dwells as the result keeps them (result.extra["dropped_dwells"])."""
    return [{**dwell_records([found[k]])[0], "misfit_mg": float(screen.misfit_g[k] * 1e3), "z": float(screen.z[k]),
             "reason": screen.reasons[k]} for k in screen.dropped]


def _screen_notes(found: list[Dwell], screen: DwellScreen) -> list[str]:
    """What the screen did, for the command's output."""
    notes = []
    if screen.floor_g > 0:
        notes.append(f"the dwell means scatter by {screen.floor_g * 1e3:.2g} mg beyond white noise (median of the "
                     "residuals); each dwell's weight includes it")
    if screen.dropped:
        notes.append(f"dropped {len(screen.dropped)} of {len(found)} dwell(s): "
                     + "; ".join(f"from {found[k].start_s:.1f} s ({found[k].samples} samples): {screen.reasons[k]}"
                                 for k in screen.dropped))
    else:
        notes.append(f"dropped 0 of {len(found)} dwell(s): each mean is within {SCREEN_Z:g} times what its noise "
                     "and the dwells' scatter explain")
    return notes
