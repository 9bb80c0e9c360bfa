"""One PDF per calibration session: settings, results with pass/fail, the static vs dynamic
comparison (seed Table 5), the methodical error budget, convergence and residual plots.

`build_report` is what both `triadcal report` and the GUI's Save step call.
"""
from __future__ import annotations

import textwrap
from datetime import UTC, datetime
from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages

from triadcal.estimator.atomic import atomic_open
from triadcal.estimator.calfile import software_version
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
from .pages import budget_table_rows, convergence_page, fmt, key_values, page, residual_page, table, verdict_rows

RESIDUAL_PLOTS_PER_PAGE = 4
NO_SERIAL = "not given"


def module_label(serial: str) -> str:
    """The module as the report names it: module SN-1, or a module without a serial number."""
    return "a module without a serial number" if serial == NO_SERIAL else f"module {serial}"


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
    session = dict(session or {})
    requirement = requirement or stand_requirements()
    coverage = float(session.get("coverage_k", DEFAULT_COVERAGE_K))
    truth = next((r for r in results if r.method == "truth"), None)
    measured = [r for r in results if r.method != "truth"]
    if not measured:
        raise ValueError("a report needs at least one result that is not the truth")
    serial = str(session.get("serial") or NO_SERIAL)
    date = str(session.get("date_utc")
               or datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z"))
    footer_base = f"triadcal {software_version()}  ·  {module_label(serial)}  ·  {date}"
    pages = []

    def footer() -> str:
        return f"{footer_base}  ·  page {len(pages) + 1}"

    judged = [(r, verdicts(r, run, requirement, coverage, truth_as_seen_by(r, truth))) for r in measured]
    pages.append(_title_page(run, results, judged, session, serial, date, requirement, coverage, footer()))
    for result, vs in judged:
        pages.append(result_page(result, vs, truth is not None, coverage, requirement, footer()))
    pages.append(_comparison_page(run, measured, truth, footer()))
    track = _track(session.get("track"))
    if track is not None:
        pages.append(convergence_page(track.in_deviation_units(run), footer(), _track_source(session)))
    items = [(_residual_title(r, run), res) for r in measured if (res := residuals(r, run)) is not None]
    for start in range(0, len(items), RESIDUAL_PLOTS_PER_PAGE):
        pages.append(residual_page(items[start:start + RESIDUAL_PLOTS_PER_PAGE], footer(), RESIDUAL_PLOTS_PER_PAGE))

    out_path = Path(out_path)
    metadata = {"Title": f"Calibration report, {module_label(serial)}", "Creator": f"triadcal {software_version()}"}
    with atomic_open(out_path, "wb") as out, PdfPages(out, metadata=metadata) as pdf:
        for fig in pages:
            pdf.savefig(fig)
    return out_path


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


def _title_page(run, results, judged, session, serial, date, requirement, coverage, footer):
    fig = page(f"Calibration report: {module_label(serial)}", footer)
    y = key_values(fig, [
        ("module serial number", serial),
        ("operator", str(session.get("operator") or "-")),
        ("stand", str(session.get("stand") or "-")),
        ("date (UTC)", date),
        ("software", f"triadcal {software_version()}"),
    ], 0.925, "Session")
    meta = run.meta
    level = meta.level_check
    sim = meta.extra.get("simulated")
    y = key_values(fig, [
        ("run file", str(session.get("run_file") or "-")),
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
    ], y, "Run")
    y = key_values(fig, [
        ("accuracy class", f"{requirement.accuracy_class_mg:g} mg, range ±{requirement.range_g:g} g, "
                           f"peak rate {requirement.peak_rate_deg_s:g} °/s"),
        ("required test accuracy", f"dW0 {requirement.dW0_mg:.2f} mg, dK {requirement.dK_percent:.4f} %, "
                                   f"angles {requirement.dalpha_arcmin:.1f}', dR {requirement.dR_mm:.1f} mm "
                                   f"(at the peak rate {requirement.peak_rate_deg_s:.3g} °/s, eq. 8)"),
        ("stand", f"levelling {requirement.levelling_arcmin:g}', angle sensors {requirement.angle_sensor_arcmin:g}'"),
        ("pass rule", rule_text(coverage) + ", u the combined standard uncertainty (type A and B)"),
    ], y, "Requirement (seed eqs. 6-8, Table 2)")
    rows = [["method", "duration", "samples", "verdict", "parameters failing or not assessed"]]
    for result, vs in judged:
        bad = [v.name for v in vs if v.status not in (RequirementStatus.NOT_REQUIRED, RequirementStatus.PASS)]
        rows.append([method_title(result), f"{result.duration_s:.1f} s",
                     str(result.samples), overall(vs), ", ".join(bad) or "-"])
    if any(r.method == "truth" for r in results):
        rows.append(["truth", "-", "-", "reference", "simulated session: errors against it are shown"])
    y = table(fig, rows, y, title="Summary", col_widths=[0.16, 0.1, 0.1, 0.12, 0.52], status_col=3,
              row_height=0.022)
    notes = [n for r in results for n in (f"{r.method}: {x}" for x in r.notes)] + list(session.get("notes") or [])
    if notes:
        fig.text(0.07, y, "Notes", fontsize=10, weight="bold", va="top")
        fig.text(0.08, y - 0.025, "\n".join(_wrap(n, 120, "    ") for n in notes), fontsize=7.5, va="top")
    return fig


def _wrap(text: str, width: int, indent: str = "") -> str:
    return "\n".join(textwrap.wrap(text, width, subsequent_indent=indent))


def result_page(result, vs, with_truth, coverage, requirement, footer, title: str | None = None):
    """One result's verdicts and uncertainty budget (a multi-module session's report has one per module)."""
    fig = page(title or f"Results: {method_title(result)} method", footer)
    fig.text(0.07, 0.935, _wrap(f"{result.samples} samples, {result.duration_s:.1f} s. Deviations from nominal: "
                                f"dK in %, dW0 in mg; angles, levelling (arcmin) and dR (mm) as estimated. "
                                f"Verdict: {rule_text(coverage, requirement)}.", 125),
             fontsize=8, color="#444444", va="top")
    rows = verdict_rows(vs, with_truth)
    budget = result.uncertainty_budget
    share = 0.45 if budget is not None else 0.8
    widths = [0.16, 0.09, 0.14, 0.12, 0.14, 0.22, 0.13] if with_truth else [0.17, 0.1, 0.16, 0.14, 0.27, 0.16]
    y = table(fig, rows, 0.9, status_col=len(rows[0]) - 1, col_widths=widths,
              row_height=min(0.022, share / len(rows)))
    if budget is not None:
        rows = budget_table_rows(budget, vs)
        first = 0.16
        widths = [first, 0.08] + [(1 - first - 0.08) / (len(rows[0]) - 2)] * (len(rows[0]) - 2)
        y = table(fig, rows, y, title="Uncertainty budget (u per part: type A, each type-B source as "
                                      "sensitivity x its sigma; deviation units)", col_widths=widths,
                  row_height=min(0.016, 0.3 / len(rows)), fontsize=6.5)
        if budget.note:
            fig.text(0.07, y + 0.008, _wrap(budget.note, 130), fontsize=7, color="#444444", va="top")
            y -= 0.02
    if result.notes:
        fig.text(0.07, y, "\n".join(_wrap(f"note: {n}", 120, "    ") for n in result.notes), fontsize=7.5, va="top")
    return fig


def _comparison_page(run, measured, truth, footer):
    fig = page("Comparison and methodical error budget", footer)
    columns = sorted(measured, key=lambda r: ("static", "scalar", "dynamic").index(r.method)
                     if r.method in ("static", "scalar", "dynamic") else 9) + ([truth] if truth else [])
    rows = table5_rows(columns)
    first = 0.25
    widths = [first] + [(1 - first) / (len(rows[0]) - 1)] * (len(rows[0]) - 1)
    y = table(fig, rows, 0.925, title="Results side by side (layout of seed Table 5)", col_widths=widths,
              fontsize=6.5 if len(columns) > 3 else 7.5, row_height=0.022)
    if any(r.method == "scalar" for r in columns):
        fig.text(0.07, y + 0.008, "The scalar method's angles are in its own frame convention (see its notes).",
                 fontsize=7, color="#444444", va="top")
        y -= 0.012
    static = next((r for r in measured if r.method == "static"), None)
    dynamic = next((r for r in measured if r.method == "dynamic"), None)
    pair = (static, dynamic) if static and dynamic else (tuple(measured[:2]) if len(measured) > 1 else None)
    if pair:
        a, b = pair
        diff = [["parameter", "unit", f"{b.method} - {a.method}", "in combined sigmas"]]
        diff += [[n, u, fmt(d, u), "-" if z is None else f"{z:+.2f}"] for n, u, d, z in differences(a, b, run)]
        y = table(fig, diff, y, title=f"Differences {b.method} - {a.method} (deviation units)",
                  col_widths=[0.3, 0.15, 0.3, 0.25], row_height=min(0.016, 0.42 / len(diff)), fontsize=7)
    rows, source = budget_rows(run, measured)
    y = table(fig, rows, y, title="Methodical error budget (seed ch. 2; METHOD.md section 5, item 4)",
              col_widths=[0.25, 0.6, 0.15], row_height=0.018)
    fig.text(0.07, y, f"Source: {source}.", fontsize=7.5, color="#444444", va="top")
    return fig
