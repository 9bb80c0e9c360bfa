"""Plain-text tables of calibration results, for the terminal and for reports.

`result_table` shows one result: value +- sigma, unit and the deviation from nominal
(dK in %, dW0 in mg, angles in arcmin). `comparison_table` puts several results side by
side with their differences and, given the truth, each error in sigmas.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .model import MISALIGNMENT_NAMES
from .results import CalibrationResult, ParameterSet, unit_of
from .runfile import RunMeta
from .triad_frame import inter_axis_angles_arcmin

MISSING = "-"


@dataclass(frozen=True)
class Nominal:
    """The datasheet values deviations are reported against, and the unit of the outputs."""

    K: tuple[float, float, float]
    W0: tuple[float, float, float]
    output_unit: str = "mV"

    @classmethod
    def from_meta(cls, meta: RunMeta) -> "Nominal":
        return cls(tuple(meta.K_nominal_mV_per_g), tuple(meta.W0_nominal_mV), meta.output_unit)

    @classmethod
    def from_result(cls, result: CalibrationResult) -> "Nominal | None":
        doc = result.extra.get("nominal")
        if not isinstance(doc, dict):
            return None
        try:
            return cls(tuple(float(x) for x in doc["K"]), tuple(float(x) for x in doc["W0"]),
                       str(result.extra.get("output_unit", "mV")))
        except (KeyError, TypeError, ValueError):
            return None

    def to_extra(self) -> dict:
        """What a result carries so that its tables can show deviations later."""
        return {"nominal": {"K": list(self.K), "W0": list(self.W0)}, "output_unit": self.output_unit}


def _unit(name: str, output_unit: str) -> str:
    return unit_of(name).replace("mV", output_unit)


def _fmt(value: float | None, unit: str) -> str:
    if value is None:
        return MISSING
    if unit == "1/g":
        return f"{value:.3e}"
    return f"{value:.4f}" if unit.endswith("/g") or unit in ("mV", "counts") else f"{value:.2f}"


def _deviation(name: str, value, sigma, nominal: Nominal | None) -> str:
    """Deviation from nominal: dK in %, dW0 in mg, an angle (nominal 0) in arcmin."""
    if value is None:
        return ""
    s = "" if sigma is None else sigma
    axis = "xyz".find(name[-1])
    if name in ("K_x", "K_y", "K_z"):
        if nominal is None:
            return ""
        k = nominal.K[axis]
        return f"{(value / k - 1) * 100:+.4f}" + ("" if s == "" else f" ± {s / k * 100:.4f}") + " %"
    if name.startswith("W0_"):
        if nominal is None:
            return ""
        k = nominal.K[axis]
        return f"{(value - nominal.W0[axis]) / k * 1e3:+.3f}" + ("" if s == "" else f" ± {s / k * 1e3:.3f}") + " mg"
    if unit_of(name) == "arcmin":
        return f"{value:+.2f}" + ("" if s == "" else f" ± {s:.2f}") + " arcmin"
    return ""


def _layout(rows: list[list[str]], right_from: int = 1) -> str:
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    lines = []
    for k, row in enumerate(rows):
        cells = [cell.ljust(w) if c < right_from else cell.rjust(w) for c, (cell, w) in enumerate(zip(row, widths))]
        lines.append("  ".join(cells).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _value_sigma(value, sigma, unit) -> str:
    if value is None:
        return MISSING
    return _fmt(value, unit) + ("" if sigma is None else f" ± {_fmt(sigma, unit)}")


def result_table(result: CalibrationResult, nominal: Nominal | None = None) -> str:
    """One result, a row per parameter: name, value ± sigma, unit, deviation from nominal."""
    nominal = nominal or Nominal.from_result(result)
    unit_name = nominal.output_unit if nominal else str(result.extra.get("output_unit", "mV"))
    values, sigmas = result.flat(), result.flat_sigma()
    rows = [["parameter", "value ± sigma", "unit", "deviation from nominal"]]
    for name, value in values.items():
        unit = _unit(name, unit_name)
        rows.append([name, _value_sigma(value, sigmas.get(name), unit), unit,
                     _deviation(name, value, sigmas.get(name), nominal)])
    head = f"method {result.method}: {result.samples} samples, {result.duration_s:.1f} s"
    notes = "".join(f"\nnote: {n}" for n in result.notes)
    return head + "\n" + _layout(rows, right_from=1) + notes


def _with_axis_angles(values: ParameterSet, flat: dict) -> dict:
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
        unit = _unit(name, unit_name)
        row = [name, unit] + [_value_sigma(f.get(name), s.get(name), unit) for _, f, s in flats]
        base = flats[0][1].get(name)
        for k, (_, f, _) in enumerate(flats[1:], start=1):
            v = f.get(name)
            other_frame = name in MISALIGNMENT_NAMES and scalar_frame[k] != scalar_frame[0]
            row.append(MISSING if v is None or base is None or other_frame else _fmt(v - base, unit))
        if truth is not None:
            row.append(_fmt(truth_flat.get(name), unit))
            for (_, f, s), t in zip(flats, truths):
                v, sg, tv = f.get(name), s.get(name), t.get(name)
                row.append(MISSING if None in (v, sg, tv) or sg == 0 else f"{(v - tv) / sg:+.2f}")
        rows.append(row)
    return _layout(rows, right_from=2)
