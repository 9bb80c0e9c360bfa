"""One PDF per calibration session: settings, results with pass/fail, the static vs dynamic
comparison (seed Table 5), the methodical error budget, convergence and residual plots.

`build_report` is what both `triadcal report` and the GUI's Save step call.
"""
from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from matplotlib.figure import Figure

from triadcal.estimator.calfile import software_version
from triadcal.estimator.methods import METHODS, order
from triadcal.estimator.requirements import RequirementStatus, StandRequirements, stand_requirements
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K
from triadcal.estimator.verdict import overall, rule_text

from .content import (
    ConvergenceTrack,
    budget_rows,
    differences,
    method_title,
    residuals,
    table5_rows,
    truth_as_seen_by,
    verdicts,
)
from .document import GAP, NOTE_COLOUR, Document, save_pdf
from .pages import budget_table_rows, convergence_page, fmt, residual_page, verdict_rows

RESIDUAL_PLOTS_PER_PAGE = 4
NOT_GIVEN = "not given"


def module_label(serial: str) -> str:
    """The module as the report names it: module SN-1, or a module without a serial number."""
    return "a module without a serial number" if serial == NOT_GIVEN else f"module {serial}"


def build_report(run: RunData, results: list[CalibrationResult], out_path, *, session: dict | None = None,
                 requirement: StandRequirements | None = None) -> Path:
    """Write the session's report as a PDF and return its path.

    results: the session's results in any order; one with method "truth" (a simulated
    session) is shown as the reference and every error against it.
    session (all optional): serial, operator, stand, date_utc, run_file, coverage_k (k in
    the pass rule U = k·u <= required, default 2), track (the dynamic calibrator's
    estimate track, a ConvergenceTrack or the path of a `calibrate --track` CSV),
    notes (list of text lines).
    requirement: the test accuracies to meet (default: seed Table 2, 10 mg class).
    """
    serial = str((session or {}).get("serial") or NOT_GIVEN)
    out_path = Path(out_path)
    save_pdf(report_pages(run, results, session=session, requirement=requirement), out_path,
             f"Calibration report, {module_label(serial)}", f"triadcal {software_version()}")
    return out_path


def report_pages(run: RunData, results: list[CalibrationResult], *, session: dict | None = None,
                 requirement: StandRequirements | None = None) -> list[Figure]:
    """The report's pages (build_report's arguments but the path)."""
    session = dict(session or {})
    requirement = requirement or stand_requirements()
    coverage = float(session.get("coverage_k", DEFAULT_COVERAGE_K))
    truth = _truth(results)
    measured = [r for r in results if not METHODS[r.method].truth]
    if not measured:
        raise ValueError("a report needs at least one result that is not the truth")
    serial = str(session.get("serial") or NOT_GIVEN)
    date = str(session.get("date_utc")
               or datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z"))
    doc = Document(f"triadcal {software_version()}  ·  {module_label(serial)}  ·  {date}")
    judged = [(r, verdicts(r, run, requirement, coverage, truth_as_seen_by(r, truth))) for r in measured]
    _title_page(doc, run, results, judged, session, serial, date, requirement, coverage)
    for result, vs in judged:
        result_page(doc, result, vs, truth is not None, coverage, requirement)
    _comparison_page(doc, run, measured, truth)
    track = _track(session.get("track"))
    if track is not None:
        convergence_page(doc, track.in_deviation_units(run), _track_source(session))
    items = [(_residual_title(r, run), res) for r in measured if (res := residuals(r, run)) is not None]
    for start in range(0, len(items), RESIDUAL_PLOTS_PER_PAGE):
        residual_page(doc, items[start:start + RESIDUAL_PLOTS_PER_PAGE], RESIDUAL_PLOTS_PER_PAGE)
    return doc.figures


def _truth(results: list[CalibrationResult]) -> CalibrationResult | None:
    """The simulator's truth among the results, if any."""
    return next((r for r in results if METHODS[r.method].truth), None)


def _residual_title(result: CalibrationResult, run: RunData) -> str:
    title = f"{method_title(result)} model"
    if result.samples != run.samples:  # e.g. the static result of the session's static run, on the dynamic run
        title += " (calibrated on another run of the session)"
    return title


def _track(source) -> ConvergenceTrack | None:
    if source is None or isinstance(source, ConvergenceTrack):
        return source
    if isinstance(source, (str, Path)):
        return ConvergenceTrack.from_csv(source)
    return ConvergenceTrack.from_estimate_track(source)


def _track_source(session: dict) -> str:
    source = session.get("track")
    what = Path(source).name if isinstance(source, (str, Path)) else "the live filter"
    return f"Filter estimates from {what}: deviations from nominal with ±1-sigma bands (left), the sigmas (right)."


def _title_page(doc, run, results, judged, session, serial, date, requirement, coverage):
    doc.page(f"Calibration report: {module_label(serial)}")
    doc.key_values("Session", [
        ("module serial number", serial),
        ("operator", str(session.get("operator") or NOT_GIVEN)),
        ("stand", str(session.get("stand") or NOT_GIVEN)),
        ("date (UTC)", date),
        ("software", f"triadcal {software_version()}"),
    ])
    meta = run.meta
    level = meta.level_check
    sim = meta.extra.get("simulated")
    run_file = session.get("run_file")
    doc.key_values("Run", [
        *([("run file", Path(run_file).name)] if run_file else []),  # a live session's run may have none
        ("samples, duration", f"{run.samples} samples, {run.duration_s:.1f} s at {run.sample_rate_hz:.0f} Hz"),
        ("angle readings", "recorded" if run.angles_rad is not None else "none (free-hand data)"),
        ("nominal R", "(" + "; ".join(f"{x:g}" for x in meta.R_nominal_mm) + ") mm"),
        ("nominal K", "; ".join(f"{x:g}" for x in meta.K_nominal_mV_per_g) + f" {meta.output_unit}/g"),
        ("nominal W0", "; ".join(f"{x:g}" for x in meta.W0_nominal_mV) + f" {meta.output_unit}"),
        ("g", f"{meta.g_mps2:.5f} m/s²"),
        ("level reading dpsi - dlambda2", "none: dlambda2, gamma_y, gamma_z not separable" if level is None else
         f"{level.delta_psi_minus_delta_lambda2_arcmin:+.2f}' ± {level.sigma_arcmin:.2f}'"),
        *([("simulated", f"peak rate {sim.get('peak_rate_deg_s', 0):.1f} °/s, noise {sim.get('noise_mg', '-')} mg")]
          if isinstance(sim, dict) else []),
    ])
    doc.key_values("Requirement (seed eqs. 6-8, Table 2)", [
        ("accuracy class", f"{requirement.accuracy_class_mg:g} mg, range ±{requirement.range_g:g} g, "
                           f"peak rate {requirement.peak_rate_deg_s:g} °/s"),
        ("required test accuracy", f"dW0 {requirement.dW0_mg:.2f} mg, dK {requirement.dK_percent:.4f} %, "
                                   f"angles {requirement.dalpha_arcmin:.1f}', dR {requirement.dR_mm:.1f} mm "
                                   f"(at the peak rate {requirement.peak_rate_deg_s:.3g} °/s, eq. 8)"),
        ("stand", f"levelling {requirement.levelling_arcmin:g}', angle sensors {requirement.angle_sensor_arcmin:g}'"),
        ("pass rule", rule_text(coverage) + ", u the combined standard uncertainty (type A and B)"),
    ])
    rows = [["method", "duration", "samples", "verdict", "parameters failing or not assessed"]]
    for result, vs in judged:
        bad = [v.name for v in vs if v.status not in (RequirementStatus.NOT_REQUIRED, RequirementStatus.PASS)]
        rows.append([method_title(result), f"{result.duration_s:.1f} s",
                     str(result.samples), overall(vs), ", ".join(bad) or "-"])
    truth = _truth(results)
    if truth is not None:
        rows.append([method_title(truth), "-", "-", "reference", "simulated session: errors against it are shown"])
    doc.table(rows, [0.17, 0.1, 0.1, 0.12, 0.51], title="Summary", status_col=3, min_row=0.022)
    notes = [f"{method_title(r)}: {n}" for r in results for n in r.notes] + list(session.get("notes") or [])
    if notes:
        doc.heading("Notes")
        for note in notes:
            doc.text(note, size=7.5, indent="    ", gap=0.3 * GAP)


def result_page(doc: Document, result, vs, with_truth, coverage, requirement, title: str | None = None) -> None:
    """One result's verdicts and uncertainty budget (a multi-module session's report has one per module)."""
    doc.page(title or f"Results: {method_title(result)} method")
    doc.text(f"{result.samples} samples, {result.duration_s:.1f} s. Deviations from nominal: "
             f"dK in %, dW0 in mg; angles, levelling (arcmin) and dR (mm) as estimated. "
             f"Verdict: {rule_text(coverage, requirement)}.", color=NOTE_COLOUR)
    rows = verdict_rows(vs, with_truth)
    widths = [0.16, 0.09, 0.14, 0.12, 0.14, 0.22, 0.13] if with_truth else [0.17, 0.1, 0.16, 0.14, 0.27, 0.16]
    budget = result.uncertainty_budget
    doc.table(rows, widths, status_col=len(rows[0]) - 1,
              min_row=min(0.017, 0.4 / len(rows)) if budget is not None else 0.02)  # room for the budget below
    if budget is not None:
        rows = budget_table_rows(budget, vs)
        doc.table(rows, [0.16, 0.08] + [0.76 / (len(rows[0]) - 2)] * (len(rows[0]) - 2),
                  title="Uncertainty budget", size=6.5, min_row=min(0.014, 0.28 / len(rows)), header_lines=2,
                  caption="u of each parameter by its parts, in the deviation units above: type A, and each "
                          "type-B source as its sensitivity times its sigma. " + budget.note)
    for note in result.notes:
        doc.text(f"note: {note}", size=7.5, indent="    ", gap=0.3 * GAP)


def _comparison_page(doc, run, measured, truth):
    doc.page("Comparison and methodical error budget")
    columns = sorted(measured, key=lambda r: order(r.method)) + ([truth] if truth else [])
    rows = table5_rows(columns)
    doc.table(rows, [0.22] + [0.78 / (len(rows[0]) - 1)] * (len(rows[0]) - 1),
              title="Results side by side (layout of seed Table 5)", size=6.5 if len(columns) > 3 else 7.5,
              min_row=0.022)
    for title in dict.fromkeys(method_title(r) for r in columns if not METHODS[r.method].sees_orientation):
        doc.text(f"The {title} method's angles are in its own frame convention (see its notes).", size=7,
                 color=NOTE_COLOUR)
    static = next((r for r in measured if r.method == "static"), None)
    dynamic = next((r for r in measured if r.method == "dynamic"), None)
    pair = (static, dynamic) if static and dynamic else (tuple(measured[:2]) if len(measured) > 1 else None)
    if pair:
        a, b = pair
        diff = [["parameter", "unit", f"{b.method} - {a.method}", "in combined sigmas"]]
        diff += [[n, u, fmt(d, u), "-" if z is None else f"{z:+.2f}"] for n, u, d, z in differences(a, b, run)]
        doc.table(diff, [0.3, 0.15, 0.3, 0.25], title=f"Differences {b.method} - {a.method} (deviation units)",
                  size=7, min_row=min(0.016, 0.42 / len(diff)))
    rows, source = budget_rows(run, measured)
    doc.table(rows, [0.25, 0.6, 0.15], title="Methodical error budget (seed ch. 2; METHOD.md section 5, item 4)",
              min_row=0.018)
    doc.text(f"Source: {source}.", size=7.5, color=NOTE_COLOUR)
