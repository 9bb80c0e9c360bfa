"""Plain-text tables of calibration results, for the terminal and for reports.

`result_table` shows one result: value +- sigma, unit and the deviation from nominal
(dK in %, dW0 in mg, angles in arcmin). `comparison_table` puts several results side by
side with their differences and, given the truth, each error in sigmas.
"""
from __future__ import annotations

from collections.abc import Sequence

from .deviation import SCALE_FACTORS, deviation, deviation_sigma, deviation_unit
from .model import MISALIGNMENT_NAMES
from .nominal import Nominal
from .requirements import StandRequirements
from .results import CalibrationResult, ParameterSet, unit_of
from .triad_frame import inter_axis_angles_arcmin
from .verdict import Verdict, overall, rule_text

MISSING = "-"


def _fmt(value: float | None, unit: str) -> str:
    if value is None:
        return MISSING
    if unit == "1/g":
        return f"{value:.3e}"
    return f"{value:.4f}" if unit.endswith("/g") or unit in ("mV", "counts") else f"{value:.2f}"


def _deviation(name: str, value: float | None, sigma: float | None, nominal: Nominal | None) -> str:
    """Deviation from nominal: dK in %, dW0 in mg, an angle (nominal 0) in arcmin."""
    if value is None or (nominal is None and name in SCALE_FACTORS + ("W0_x", "W0_y", "W0_z")):
        return ""
    unit = deviation_unit(name)
    if unit not in ("%", "mg", "arcmin"):
        return ""
    digits = {"%": 4, "mg": 3, "arcmin": 2}[unit]
    dev = deviation(name, value, nominal) if nominal else value
    text = f"{dev:+.{digits}f}"
    if sigma is not None:
        text += f" ± {deviation_sigma(name, sigma, nominal) if nominal else sigma:.{digits}f}"
    return f"{text} {unit}"


def text_table(rows: list[list[str]], right_from: int = 1) -> str:
    """Rows of cells in aligned columns, the first row a header ruled off below; the columns from
    `right_from` on are right-aligned (numbers)."""
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    lines = []
    for k, row in enumerate(rows):
        cells = [cell.ljust(w) if c < right_from else cell.rjust(w) for c, (cell, w) in enumerate(zip(row, widths))]
        lines.append("  ".join(cells).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def value_with_sigma(value: float | None, sigma: float | None, unit: str) -> str:
    """'value ± sigma' with the digits the unit wants; '-' for a value the method cannot observe."""
    if value is None:
        return MISSING
    return _fmt(value, unit) + ("" if sigma is None else f" ± {_fmt(sigma, unit)}")


def result_table(result: CalibrationResult, nominal: Nominal | None = None) -> str:
    """One result, a row per parameter: name, value ± sigma, unit, deviation from nominal."""
    nominal = nominal or result.nominal()
    unit_name = nominal.output_unit if nominal else str(result.extra.get("output_unit", "mV"))
    values, sigmas = result.flat(), result.flat_sigma()
    rows = [["parameter", "value ± sigma", "unit", "deviation from nominal"]]
    for name, value in values.items():
        unit = unit_of(name, unit_name)
        rows.append([name, value_with_sigma(value, sigmas.get(name), unit), unit,
                     _deviation(name, value, sigmas.get(name), nominal)])
    head = f"method {result.method}: {result.samples} samples, {result.duration_s:.1f} s"
    notes = "".join(f"\nnote: {n}" for n in result.notes)
    return head + "\n" + text_table(rows, right_from=1) + notes


def budget_table(result: CalibrationResult, output_unit: str = "mV") -> str:
    """The result's uncertainty budget: per parameter type A, each type-B source's share
    (sensitivity per arcmin in brackets) and u, in the result's units."""
    budget = result.uncertainty_budget
    if budget is None:
        return "no uncertainty budget in this result (written before they were kept): sigma as stated"
    units = {name: unit_of(name, output_unit) for name in budget.parameters}
    head = "uncertainty budget (u = root sum of squares of the parts)"
    note = f"\nnote: {budget.note}" if budget.note else ""
    return head + "\n" + text_table(budget.rows(units), right_from=2) + note


def verdict_table(verdicts: Sequence[Verdict], requirement: StandRequirements) -> str:
    """Each required parameter: deviation, u, U = k u against the requirement, the verdict."""
    judged = [v for v in verdicts if v.required is not None]
    if not judged:
        return "nothing this result holds is required"
    rows = [["parameter", "deviation", "u", "U = k u", "required", "unit", "verdict"]]
    for v in judged:
        rows.append([v.name, _fmt_dev(v.value), _fmt_dev(v.sigma), _fmt_dev(v.expanded), _fmt_dev(v.required),
                     v.unit, str(v.status)])
    k = judged[0].k
    return (f"verdict: {overall(list(verdicts))} ({rule_text(k, requirement)})\n"
            + text_table(rows, right_from=1))


def verdict_comparison_table(columns: Sequence[tuple[str, Sequence[Verdict]]], requirement: StandRequirements) -> str:
    """Several results' verdicts side by side: per required parameter each one's U = k u and
    verdict, and with the truth whether it lies within value +- U; the overall verdicts below."""
    if not columns:
        raise ValueError("nothing to judge")
    by_label = [(label, {v.name: v for v in verdicts}) for label, verdicts in columns]
    names = list(dict.fromkeys(v.name for _, verdicts in columns for v in verdicts if v.required is not None))
    if not names:
        return "nothing these results hold is required"
    rows = [["parameter", "unit", "required", *(f"{label} U = k u" for label, _ in by_label)]]
    for name in names:
        first = next(v[name] for _, v in by_label if name in v)
        cells = [name, first.unit, _fmt_dev(first.required)]
        for _, verdicts in by_label:
            v = verdicts.get(name)
            cells.append(MISSING if v is None else f"{_fmt_dev(v.expanded)} {v.status}" + _inside(v))
        rows.append(cells)
    k = next(v.k for _, verdicts in columns for v in verdicts)
    overall_line = "   ".join(f"{label}: {overall(list(verdicts))}" for label, verdicts in columns)
    return f"verdicts ({rule_text(k, requirement)})\n" + text_table(rows, right_from=2) + f"\noverall: {overall_line}"


def _inside(verdict: Verdict) -> str:
    inside = verdict.truth_inside
    return "" if inside is None else (", truth inside U" if inside else ", truth OUTSIDE U")


def _fmt_dev(value: float | None) -> str:
    return MISSING if value is None else f"{value:.4g}"


def _with_axis_angles(values: ParameterSet, flat: dict[str, float | None]) -> dict[str, float | None]:
    if any(k is None for k in values.K_mV_per_g):
        return flat
    return flat | {f"axes_{pair}": v for pair, v in inter_axis_angles_arcmin(values).items()}


def comparison_table(columns: Sequence[tuple[str, CalibrationResult]], truth: CalibrationResult | None = None,
                     truth_per_column: Sequence[ParameterSet | None] | None = None) -> str:
    """Results side by side, each later one's difference from the first, and with the truth each error in sigmas.

    truth_per_column: the truth as each column can observe it (a scalar result's convention),
    defaulting to `truth` itself. Angles of results in different frame conventions (scalar
    and not) are not differenced; the frame-independent angles between the sensitive axes
    (rows axes_xy, axes_xz, axes_yz) are.
    """
    if not columns:
        raise ValueError("nothing to compare")
    flats = [(label, _with_axis_angles(r.values, r.flat()), r.flat_sigma()) for label, r in columns]
    scalar_frame = [r.method == "scalar" for _, r in columns]
    names = list(dict.fromkeys(n for _, f, _ in flats for n in f))
    truths = truth_flat = None
    if truth is not None:
        truth_flat = _with_axis_angles(truth.values, truth.flat())
        truths = [_with_axis_angles(t, t.flat()) if t is not None else truth_flat
                  for t in (truth_per_column or [None] * len(columns))]
    unit_name = next((str(r.extra["output_unit"]) for _, r in columns if "output_unit" in r.extra), "mV")
    first = flats[0][0]
    header = ["parameter", "unit"] + [label for label, _, _ in flats]
    header += [f"{label} - {first}" for label, _, _ in flats[1:]]
    if truth is not None:
        header += ["truth"] + [f"{label} err/sigma" for label, _, _ in flats]
    rows = [header]
    for name in names:
        unit = unit_of(name, unit_name)
        row = [name, unit] + [value_with_sigma(f.get(name), s.get(name), unit) for _, f, s in flats]
        base = flats[0][1].get(name)
        for k, (_, f, _) in enumerate(flats[1:], start=1):
            v = f.get(name)
            other_frame = name in MISALIGNMENT_NAMES and scalar_frame[k] != scalar_frame[0]
            row.append(MISSING if v is None or base is None or other_frame else _fmt(v - base, unit))
        if truth is not None:
            assert truth_flat is not None and truths is not None  # both set with truth
            row.append(_fmt(truth_flat.get(name), unit))
            for (_, f, s), t in zip(flats, truths):
                v, sg, tv = f.get(name), s.get(name), t.get(name)
                row.append(MISSING if v is None or sg is None or tv is None or sg == 0 else f"{(v - tv) / sg:+.2f}")
        rows.append(row)
    return text_table(rows, right_from=2)
