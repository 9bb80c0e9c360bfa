"""The run interchange format of METHOD.md section 8: a CSV file and a JSON sidecar.

Two additions to section 8: the lambda columns may be empty (free-hand data recorded
without a stand), and the sidecar may name `output_unit` ("mV" by default, or
"counts"). Every defect in a file raises RunFileError with one line that names the
file, the row or key and what is wrong.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .jsonfile import read_json, write_json
from .nominal import DEFAULT_NOMINAL

RUN_FORMAT = "accel-triad-run/1"
CSV_HEADER = ("t_s", "lambda1_deg", "lambda2_deg", "wx_mV", "wy_mV", "wz_mV")
OUTPUT_UNITS = ("mV", "counts")


class RunFileError(ValueError):
    """A run file that cannot be read; the message names the file and the defect."""


@dataclass(frozen=True)
class LevelCheck:
    """The extra step's measurement z = dpsi - dlambda2 and its 1-sigma, in arcmin."""

    delta_psi_minus_delta_lambda2_arcmin: float
    sigma_arcmin: float = 0.5

    def to_json(self) -> dict[str, Any]:
        return {"delta_psi_minus_delta_lambda2_arcmin": self.delta_psi_minus_delta_lambda2_arcmin,
                "sigma_arcmin": self.sigma_arcmin}


@dataclass(frozen=True)
class RunMeta:
    R_nominal_mm: tuple[float, ...] = DEFAULT_NOMINAL.R_mm
    K_nominal_mV_per_g: tuple[float, ...] = DEFAULT_NOMINAL.K
    W0_nominal_mV: tuple[float, ...] = DEFAULT_NOMINAL.W0
    g_mps2: float = DEFAULT_NOMINAL.g_mps2
    level_check: LevelCheck | None = None
    output_unit: str = "mV"
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        doc = {"format": RUN_FORMAT,
               "R_nominal_mm": list(self.R_nominal_mm),
               "K_nominal_mV_per_g": list(self.K_nominal_mV_per_g),
               "W0_nominal_mV": list(self.W0_nominal_mV),
               "g_mps2": self.g_mps2}
        if self.level_check is not None:
            doc["level_check"] = self.level_check.to_json()
        if self.output_unit != "mV":
            doc["output_unit"] = self.output_unit
        doc.update({k: v for k, v in self.extra.items() if k not in doc})
        return doc


@dataclass(frozen=True)
class RunData:
    """One recording: times (n,), angle readings in rad (n, 2) or None, outputs (n, 3)."""

    t: np.ndarray
    angles_rad: np.ndarray | None
    outputs: np.ndarray
    meta: RunMeta

    @property
    def samples(self) -> int:
        return len(self.t)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def sample_rate_hz(self) -> float:
        return (len(self.t) - 1) / self.duration_s if self.duration_s > 0 else float("nan")

    def slice(self, start: int, stop: int) -> RunData:
        angles = None if self.angles_rad is None else self.angles_rad[start:stop]
        return RunData(self.t[start:stop], angles, self.outputs[start:stop], self.meta)


def sidecar_path(csv_path: Path) -> Path:
    return Path(csv_path).with_suffix(".json")


def write_run(csv_path: str | Path, run: RunData) -> None:
    csv_path = Path(csv_path)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    columns = [run.t[:, None]]
    if run.angles_rad is not None:
        columns.append(np.degrees(run.angles_rad))
    columns.append(run.outputs)
    table = np.hstack(columns)
    with open(csv_path, "w", newline="") as out:
        out.write(",".join(CSV_HEADER) + "\n")
        if run.angles_rad is not None:
            np.savetxt(out, table, fmt=["%.6f", "%.9f", "%.9f", "%.6f", "%.6f", "%.6f"], delimiter=",")
        else:
            np.savetxt(out, table, fmt="%.6f,,,%.6f,%.6f,%.6f")
    write_json(sidecar_path(csv_path), run.meta.to_json())


def read_run(csv_path: str | Path) -> RunData:
    csv_path = Path(csv_path)
    if not csv_path.exists():
        raise RunFileError(f"{csv_path}: no such file")
    meta = read_meta(sidecar_path(csv_path))
    t, angles, outputs = _read_table(csv_path)
    return RunData(t, angles, outputs, meta)


def read_meta(json_path: Path) -> RunMeta:
    name = json_path.name
    doc = read_json(json_path, RunFileError, missing="missing sidecar (the run's JSON file with the same stem)")
    if not isinstance(doc, dict):
        raise RunFileError(f"{name}: the sidecar must be a JSON object")
    if doc.get("format") != RUN_FORMAT:
        raise RunFileError(f"{name}: key 'format' is {doc.get('format')!r}, expected {RUN_FORMAT!r}")

    def triple(key: str, default: tuple[float, ...] | None = None) -> tuple[float, ...]:
        if key not in doc:
            if default is None:
                raise RunFileError(f"{name}: missing key '{key}'")
            return default
        value = doc[key]
        if (not isinstance(value, list) or len(value) != 3
                or not all(_is_finite_number(v) for v in value)):
            raise RunFileError(f"{name}: key '{key}' must be a list of three finite numbers, got {value!r}")
        return tuple(float(v) for v in value)

    def number(key: str, value: Any, positive: bool = False) -> float:
        if not _is_finite_number(value) or (positive and value <= 0):
            kind = "a positive number" if positive else "a finite number"
            raise RunFileError(f"{name}: key '{key}' must be {kind}, got {value!r}")
        return float(value)

    K = triple("K_nominal_mV_per_g")
    if min(abs(k) for k in K) == 0:
        raise RunFileError(f"{name}: key 'K_nominal_mV_per_g' has a zero scale factor")
    level = None
    if doc.get("level_check") is not None:
        lc = doc["level_check"]
        if not isinstance(lc, dict) or "delta_psi_minus_delta_lambda2_arcmin" not in lc:
            raise RunFileError(f"{name}: key 'level_check' must hold 'delta_psi_minus_delta_lambda2_arcmin'")
        level = LevelCheck(
            number("level_check.delta_psi_minus_delta_lambda2_arcmin", lc["delta_psi_minus_delta_lambda2_arcmin"]),
            number("level_check.sigma_arcmin", lc.get("sigma_arcmin", 0.5), positive=True))
    unit = doc.get("output_unit", "mV")
    if unit not in OUTPUT_UNITS:
        raise RunFileError(f"{name}: key 'output_unit' is {unit!r}, expected one of {OUTPUT_UNITS}")
    known = {"format", "R_nominal_mm", "K_nominal_mV_per_g", "W0_nominal_mV", "g_mps2", "level_check", "output_unit"}
    return RunMeta(
        R_nominal_mm=triple("R_nominal_mm"),
        K_nominal_mV_per_g=K,
        W0_nominal_mV=triple("W0_nominal_mV"),
        g_mps2=number("g_mps2", doc.get("g_mps2", DEFAULT_NOMINAL.g_mps2), positive=True),
        level_check=level,
        output_unit=unit,
        extra={k: v for k, v in doc.items() if k not in known},
    )


def _is_finite_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _read_table(path: Path) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    name = path.name
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RunFileError(f"{name}: not a text file") from None
    fast = _read_table_fast(text)
    if fast is not None:
        return fast
    lines = text.splitlines()
    if not lines:
        raise RunFileError(f"{name}: empty file, expected the header {','.join(CSV_HEADER)}")
    header = [h.strip() for h in lines[0].split(",")]
    missing = [c for c in CSV_HEADER if c not in header]
    if missing:
        raise RunFileError(f"{name}: row 1 (header): missing column(s) {', '.join(missing)}")
    index = [header.index(c) for c in CSV_HEADER]
    rows = [line for line in lines[1:] if line.strip()]
    if not rows:
        raise RunFileError(f"{name}: no data rows after the header")
    table = np.full((len(rows), 6), np.nan)
    has_angle = np.zeros(len(rows), dtype=bool)
    for r, cells in enumerate(csv.reader(rows)):
        row_no = r + 2
        if len(cells) != len(header):
            raise RunFileError(f"{name}: row {row_no}: {len(cells)} cells, the header has {len(header)}")
        picked = [cells[i].strip() for i in index]
        for c, cell in enumerate(picked):
            if cell == "" and c in (1, 2):
                continue
            try:
                value = float(cell)
            except ValueError:
                raise RunFileError(f"{name}: row {row_no}, column {CSV_HEADER[c]}: "
                                   f"not a number: {cell!r}") from None
            if not math.isfinite(value):
                raise RunFileError(f"{name}: row {row_no}, column {CSV_HEADER[c]}: {cell} is not a finite number")
            table[r, c] = value
        angle_cells = (picked[1] != "", picked[2] != "")
        if angle_cells[0] != angle_cells[1]:
            raise RunFileError(f"{name}: row {row_no}: one lambda column is empty and the other is not")
        has_angle[r] = angle_cells[0]
    if has_angle.any() and not has_angle.all():
        first = int(np.argmin(has_angle)) + 2 if has_angle[0] else int(np.argmax(has_angle)) + 2
        raise RunFileError(f"{name}: row {first}: the lambda columns must be filled in every row or in none")
    t = table[:, 0]
    steps = np.diff(t)
    if (steps <= 0).any():
        bad = int(np.argmax(steps <= 0)) + 3
        raise RunFileError(f"{name}: row {bad}, column t_s: time not strictly increasing "
                           f"({t[bad - 3]:g} then {t[bad - 2]:g})")
    angles = np.radians(table[:, 1:3]) if has_angle.all() else None
    return t, angles, table[:, 3:6].copy()


def _read_table_fast(text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The common case, a clean file with every column filled, read by numpy.

    Anything unusual returns None, and the careful reader then finds and names it.
    """
    if not text.startswith(",".join(CSV_HEADER) + "\n") or text.count("\n") < 2:
        return None
    try:
        table = np.loadtxt(text.splitlines()[1:], delimiter=",", ndmin=2)
    except ValueError:
        return None
    if table.shape[1] != 6 or len(table) == 0 or not np.isfinite(table).all() or (np.diff(table[:, 0]) <= 0).any():
        return None
    return table[:, 0].copy(), np.radians(table[:, 1:3]), table[:, 3:6].copy()
