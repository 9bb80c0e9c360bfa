"""What the report shows, as plain data: verdicts, the Table 5 comparison, residuals,
the convergence history and the methodical error budget. No plotting here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from triadcal.app.session.report_units import label
from triadcal.estimator.deviation import deviation, deviation_sigma, deviation_unit
from triadcal.estimator.dwell import CalibrationInputError, find_dwells
from triadcal.estimator.dynamic import EstimateTrack, Regime
from triadcal.estimator.methods import METHODS, row_of
from triadcal.estimator.model import ARCMIN, AXES, MISALIGNMENT_NAMES, platter_rate, sensor_output, specific_force
from triadcal.estimator.requirements import StandRequirements
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData
from triadcal.estimator.triad_frame import to_scalar_convention
from triadcal.estimator.verdict import Verdict, judge


def method_title(result: CalibrationResult) -> str:
    """The method's title; a static result corrected by a dynamic run's levelling says so."""
    return row_of(result.method, result.extra).title


# --- deviations from nominal and pass/fail ---------------------------------------------------------

def verdicts(result: CalibrationResult, run: RunData, requirement: StandRequirements, k: float,
             truth: CalibrationResult | None = None) -> list[Verdict]:
    """Every parameter of the result by the one rule (estimator.verdict), against the run's nominal."""
    return judge(result, run.meta.nominal(), requirement, k, truth)


def truth_as_seen_by(result: CalibrationResult, truth: CalibrationResult | None) -> CalibrationResult | None:
    """The truth in the frame convention of the result: the scalar method sees a rotated triad."""
    if truth is None or METHODS[result.method].sees_orientation:
        return truth
    return replace(truth, values=to_scalar_convention(truth.values))


# --- seed Table 5 -----------------------------------------------------------------------------------

TABLE5_ANGLES = ("alpha_y", "beta_z", "alpha_x", "gamma_z", "beta_x", "gamma_y")


def format_angle(arcmin: float | None) -> str:
    """The seed's style: -30.2', 1°12.4'."""
    if arcmin is None:
        return "-"
    sign = "-" if arcmin < 0 else ""
    a = abs(arcmin)
    degrees = int(a // 60)
    minutes = a - 60 * degrees
    if round(minutes, 1) >= 60.0:
        degrees, minutes = degrees + 1, 0.0
    return f"{sign}{degrees}°{minutes:.1f}'" if degrees else f"{sign}{minutes:.1f}'"


def _triple(values, fmt: str) -> str:
    return " ".join("-" if v is None else format(v, fmt) for v in values)


def table5_rows(results: list[CalibrationResult]) -> list[list[str]]:
    """Header plus the rows of seed Table 5, one column per result."""
    rows = [["", *(method_title(r) for r in results)]]
    flats = [r.flat() for r in results]
    rows.append(["K x; y; z, mV/g", *(_triple([f.get(f"K_{a}") for a in AXES], ".2f") for f in flats)])
    rows.append(["W0 x; y; z, mV", *(_triple([f.get(f"W0_{a}") for a in AXES], ".1f") for f in flats)])
    for part in (TABLE5_ANGLES[:3], TABLE5_ANGLES[3:]):  # the seed's one row, in two to fit the page
        rows.append(["; ".join(label(n) for n in part),
                     *("; ".join(format_angle(f.get(n)) for n in part) for f in flats)])
    rows.append([f"{label('delta_psi')}; {label('delta_theta_c')} estimated",
                 *("-" if f.get("delta_psi") is None else
                   f"{format_angle(f.get('delta_psi'))}; {format_angle(f.get('delta_theta_c'))}" for f in flats)])
    rows.append(["dR estimated, mm",
                 *("-" if f.get("dR_x") is None else "(" + "; ".join(f"{f[f'dR_{a}']:.1f}" for a in AXES) + ")"
                   for f in flats)])
    rows.append(["angle offset, ms; clock drift, ppm",   # METHOD.md section 9, dynamic only
                 *("-" if f.get("offset_ms") is None else f"{f['offset_ms']:.2f}; {f.get('drift_ppm') or 0.0:.1f}"
                   for f in flats)])
    rows.append(["duration", *(_duration(r.duration_s) for r in results)])
    return rows


def _duration(seconds: float) -> str:
    if not seconds:
        return "-"
    return f"{seconds / 60:.1f} min" if seconds >= 120 else f"{seconds:.0f} s"


def differences(a: CalibrationResult, b: CalibrationResult, run: RunData) -> list[tuple[str, str, float, float | None]]:
    """(name, unit, b - a, (b - a)/sqrt(sa^2 + sb^2)) in deviation units, for parameters both have."""
    va, vb, sa, sb = a.flat(), b.flat(), a.flat_sigma(), b.flat_sigma()
    nominal = run.meta.nominal()
    out = []
    for name, value_a in va.items():
        value_b = vb.get(name)
        if value_a is None or value_b is None:
            continue
        d = deviation(name, value_b, nominal) - deviation(name, value_a, nominal)
        sigma_a, sigma_b = (deviation_sigma(name, sigmas.get(name), nominal) for sigmas in (sa, sb))
        combined = math.hypot(sigma_a, sigma_b) if sigma_a is not None and sigma_b is not None else None
        out.append((name, deviation_unit(name), d, d / combined if combined else None))
    return out


# --- residuals ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Residuals:
    """Measured minus modelled outputs, in mg, per time bin (dynamic) or per dwell (static)."""

    t: np.ndarray            # bin centres or dwell mid-times, s
    mg: np.ndarray           # (n, 3)
    per_dwell: bool
    rms_mg: np.ndarray       # (3,) of the unbinned residuals
    noise_mg: np.ndarray     # (3,) 1-sigma of one point if the residuals were white noise


def modelled_outputs(result: CalibrationResult, run: RunData) -> np.ndarray:
    """The outputs the result's model predicts from the angle readings (METHOD.md sections 2-4).

    Rates and accelerations are differences of the readings; levelling errors and dR are the
    result's own, zero where it has none.
    """
    flat = result.flat()
    dpsi, dtheta_c, dlambda2 = ((flat.get(k) or 0.0) * ARCMIN for k in ("delta_psi", "delta_theta_c", "delta_lambda2"))
    dR = np.array([flat.get(f"dR_{a}") or 0.0 for a in AXES]) / 1e3
    lever = np.asarray(run.meta.R_nominal_mm) / 1e3 + dR
    readings = run.angles_rad
    assert readings is not None, "a run without angle readings has no modelled outputs (residuals() checks)"
    rate = np.gradient(readings, run.t, axis=0)
    acc = np.gradient(rate, run.t, axis=0)
    # dtheta and dlambda1 act as their sum on the outer axis (METHOD.md section 2).
    f = specific_force(readings[:, 0], readings[:, 1] + dlambda2, rate[:, 0], rate[:, 1], acc[:, 0], acc[:, 1],
                       lever, dpsi, dtheta_c, run.meta.g_mps2)
    return sensor_output(f, result.triad())


def residuals(result: CalibrationResult, run: RunData, bin_s: float = 1.0) -> Residuals | None:
    if run.angles_rad is None or len(run.t) < 3:
        return None
    mg = (run.outputs - modelled_outputs(result, run)) / np.asarray(run.meta.K_nominal_mV_per_g) * 1e3
    rms = np.sqrt(np.mean(mg**2, axis=0))
    try:
        dwells = find_dwells(run, detector="angles")
    except CalibrationInputError:
        dwells = []
    moving_share = 1.0 - sum(d.samples for d in dwells) / len(run.t)
    if len(dwells) >= 6 and moving_share < 0.5:  # a static plan: one point per dwell
        t = np.array([run.t[d.start] + d.length_s / 2 for d in dwells])
        means = np.array([mg[d.start:d.stop].mean(axis=0) for d in dwells])
        inside = np.concatenate([np.arange(d.start, d.stop) for d in dwells])
        rms = np.sqrt(np.mean(mg[inside] ** 2, axis=0))
        return Residuals(t, means, True, rms, rms / np.sqrt(np.mean([d.samples for d in dwells])))
    edges = np.arange(run.t[0], run.t[-1] + bin_s, bin_s)
    index = np.clip(np.searchsorted(edges, run.t, side="right") - 1, 0, len(edges) - 1)
    counts = np.bincount(index, minlength=len(edges))
    sums = np.stack([np.bincount(index, mg[:, i], minlength=len(edges)) for i in range(3)], axis=1)
    keep = counts > 0
    return Residuals(edges[keep] + bin_s / 2, sums[keep] / counts[keep, None], False, rms,
                     rms / np.sqrt(np.median(counts[keep])))


# --- convergence track ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class ConvergenceTrack:
    """Value and 1-sigma of each parameter per filter step, report units; NaN where not separable."""

    t: np.ndarray
    still: np.ndarray               # bool per step: regime I
    values: dict[str, np.ndarray]
    sigma: dict[str, np.ndarray]

    def in_deviation_units(self, run: RunData) -> ConvergenceTrack:
        """W0 in mg and K in % from nominal, as the requirements are stated; the rest unchanged."""
        nominal = run.meta.nominal()
        return ConvergenceTrack(self.t, self.still,
                                {n: deviation(n, v, nominal) for n, v in self.values.items()},
                                {n: deviation_sigma(n, s, nominal) for n, s in self.sigma.items()})

    @classmethod
    def from_estimate_track(cls, track) -> ConvergenceTrack:
        """From an EstimateTrack (the dynamic calibrator's, or one read from its CSV)."""
        values, sigma = np.asarray(track.values), np.asarray(track.sigma)
        return cls(np.asarray(track.t), np.array([r is Regime.STILL for r in track.regimes]),
                   {n: values[:, k] for k, n in enumerate(track.names)},
                   {n: sigma[:, k] for k, n in enumerate(track.names)})

    @classmethod
    def from_csv(cls, path) -> ConvergenceTrack:
        """The file of `triadcal calibrate --track` (EstimateTrack's CSV)."""
        return cls.from_estimate_track(EstimateTrack.from_csv(path))


# --- methodical error budget (METHOD.md section 5, item 4) ---------------------------------------------

def budget_rows(run: RunData, results: list[CalibrationResult]) -> tuple[list[list[str]], str]:
    """The budget as table rows and where it comes from.

    The dynamic result carries the one its filter computed; otherwise it is computed here
    with the same function from the run (duration, peak platter rate from the readings) and
    the first result's largest misalignment.
    """
    dynamic = next((r for r in results if r.method == "dynamic" and isinstance(r.extra.get("budget"), dict)), None)
    if dynamic is not None:
        doc, source = dynamic.extra["budget"], "computed by the dynamic method for this run"
    else:
        doc, source = _budget_for_run(run, results[0]).to_json(), (
            f"computed for this run's duration and motion with the {results[0].method} result's angles")
    rows = [["effect", "basis", "bias error, mg"]]
    for item in doc.get("items", []):
        rows.append([str(item.get("name", "-")), str(item.get("basis", "")), f"{float(item.get('mg', 0.0)):.3f}"])
    if "total_rss_mg" in doc:
        rows.append(["total (root sum of squares)", "", f"{float(doc['total_rss_mg']):.3f}"])
    return rows, source


def _budget_for_run(run: RunData, result: CalibrationResult):
    from triadcal.estimator.budget import methodical_budget, run_temperature

    peak_rate = 0.0
    if run.angles_rad is not None and len(run.t) > 2:
        l2 = run.angles_rad[:, 1]
        rate = np.gradient(run.angles_rad, run.t, axis=0)
        peak_rate = float(np.linalg.norm(platter_rate(l2, rate[:, 0], rate[:, 1]), axis=1).max())
    flat = result.flat()
    angles = [abs(a) for a in (flat.get(n) for n in MISALIGNMENT_NAMES) if a is not None]
    dlambda2 = flat.get("delta_lambda2")
    return methodical_budget(run.duration_s, peak_rate, max(angles, default=0.0) * ARCMIN,
                             None if dlambda2 is None else dlambda2 * ARCMIN,
                             temperature=run_temperature(run.t, run.temp_C, run.duration_s))
