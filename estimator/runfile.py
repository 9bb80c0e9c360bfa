"""The run interchange format of METHOD.md section 8: a CSV file and a JSON sidecar.

Two additions to section 8: the lambda columns may be empty (free-hand data recorded
without a stand), and the sidecar may name `output_unit` ("mV" by default, or
"counts"). Every defect in a file raises RunFileError with one line that names the
file, the row or key and what is wrong.
"""
from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import Named, WriteError, atomic_open, check_outputs
from .bounded_lines import BoundedLines
from .errors import InputError
from .jsonfile import read_json, write_json
from .model import LevelCheck
from .nominal import DEFAULT_NOMINAL, Nominal, as_triple, nominal_problem
from .uncertainty import StandAccuracy

RUN_FORMAT = "accel-triad-run/1"
CSV_HEADER = ("t_s", "lambda1_deg", "lambda2_deg", "wx_mV", "wy_mV", "wz_mV")
TEMP_COLUMN = "temp_C"  # optional, after the outputs: the module's temperature, filled in every row
OUTPUT_UNITS = ("mV", "counts")


class RunFileError(InputError):
    """A run file that cannot be read; the message names the file and the defect."""


@dataclass(frozen=True)
class RunMeta:
    R_nominal_mm: tuple[float, ...] = DEFAULT_NOMINAL.R_mm
    K_nominal_mV_per_g: tuple[float, ...] = DEFAULT_NOMINAL.K
    W0_nominal_mV: tuple[float, ...] = DEFAULT_NOMINAL.W0
    g_mps2: float = DEFAULT_NOMINAL.g_mps2
    level_check: LevelCheck | None = None
    output_unit: str = "mV"
    extra: dict[str, Any] = field(default_factory=dict)
    # Readings left out for their time stamps, by stream and reason (app.acquisition.stamps).
    dropped_samples: dict[str, dict[str, int]] = field(default_factory=dict)

    def nominal(self) -> Nominal:
        """The datasheet values the sidecar states, which the run's methods read it against."""
        return Nominal(as_triple(self.K_nominal_mV_per_g), as_triple(self.W0_nominal_mV), self.output_unit,
                       as_triple(self.R_nominal_mm), float(self.g_mps2))

    def stand_accuracy(self) -> StandAccuracy:
        """The sidecar's `stand_accuracy`, or Table 2's defaults where it says nothing."""
        return StandAccuracy.from_json(self.extra.get("stand_accuracy"))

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
        if self.dropped_samples:
            doc["dropped_samples"] = self.dropped_samples
        doc.update({k: v for k, v in self.extra.items() if k not in doc})
        return doc


@dataclass(frozen=True)
class RunData:
    """One recording: times (n,), angle readings in rad (n, 2) or None, outputs (n, 3), and the
    module's temperature in deg C (n,) where it reports one."""

    t: np.ndarray
    angles_rad: np.ndarray | None
    outputs: np.ndarray
    meta: RunMeta
    temp_C: np.ndarray | None = None

    @property
    def samples(self) -> int:
        return len(self.t)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def sample_rate_hz(self) -> float:
        return (len(self.t) - 1) / self.duration_s if self.duration_s > 0 else float("nan")

    @property
    def mean_temp_C(self) -> float | None:
        """The temperature the run was made at (a calibration file's temperature_C), None if not measured."""
        return None if self.temp_C is None or not len(self.temp_C) else float(np.mean(self.temp_C))

    def slice(self, start: int, stop: int) -> RunData:
        angles = None if self.angles_rad is None else self.angles_rad[start:stop]
        temp = None if self.temp_C is None else self.temp_C[start:stop]
        return RunData(self.t[start:stop], angles, self.outputs[start:stop], self.meta, temp)


def sidecar_path(csv_path: Path) -> Path:
    return Path(csv_path).with_suffix(".json")


def run_csv_path(sidecar: Path) -> Path:
    """The run whose sidecar this is: sidecar_path's inverse."""
    return Path(sidecar).with_suffix(".csv")


def run_files(csv_path: str | Path, what: str = "") -> list[Named]:
    """A run's two files, the CSV and its sidecar, each named by `what` (for check_outputs)."""
    return [(what, Path(csv_path)), (f"{what}'s sidecar".strip() if what else "", sidecar_path(Path(csv_path)))]


def run_outputs(csv_path: str | Path, what: str = "") -> list[Named]:
    """The two files a run written at `csv_path` makes; a CSV named .json is refused (its sidecar is)."""
    csv_path = Path(csv_path)
    if csv_path.suffix.lower() == ".json":
        raise WriteError(f"{what} {csv_path}: a run's CSV cannot end in .json: its sidecar is the .json file".strip())
    return [(what, csv_path), (what, sidecar_path(csv_path))]


def check_run_output(csv_path: str | Path, *, inputs: Iterable[str | Path] = (), what: str = "") -> Path:
    """Check, before any work, that a run (the CSV and its sidecar) can be written there and is no input."""
    check_outputs(run_outputs(csv_path, what), [("", source) for source in inputs])
    return Path(csv_path)


def write_run(csv_path: str | Path, run: RunData) -> None:
    """The CSV and its sidecar, each written atomically; a non-finite value is refused before either."""
    with RunWriter(csv_path, run.meta, with_angles=run.angles_rad is not None,
                   with_temperature=run.temp_C is not None) as writer:
        writer.write(run.t, run.angles_rad, run.outputs, run.temp_C)


class RunWriter:
    """A run written block by block, so a long one never has to be in memory whole.

    `with RunWriter(path, meta, with_angles=True) as w: w.write(t, angles_rad, outputs)`; the
    CSV appears (atomically) when the block ends without error, then its sidecar. With
    with_temperature every block carries temp_C too (the optional column).
    """

    def __init__(self, csv_path: str | Path, meta: RunMeta, *, with_angles: bool,
                 with_temperature: bool = False) -> None:
        self.path = Path(csv_path)
        self.meta = meta
        self.with_angles = with_angles
        self.with_temperature = with_temperature
        self.header = CSV_HEADER + ((TEMP_COLUMN,) if with_temperature else ())
        self.rows = 0
        self._open = atomic_open(self.path, newline="")

    def __enter__(self) -> RunWriter:
        self._out = self._open.__enter__()
        self._out.write(",".join(self.header) + "\n")
        return self

    def write(self, t: np.ndarray, angles_rad: np.ndarray | None, outputs: np.ndarray,
              temp_C: np.ndarray | None = None) -> None:
        columns = [np.asarray(t, dtype=float)[:, None]]
        names = [CSV_HEADER[0]]
        if self.with_angles:
            if angles_rad is None:
                raise ValueError(f"{self.path}: a run with angle readings needs them in every block")
            columns.append(np.degrees(angles_rad))
            names += CSV_HEADER[1:3]
        columns.append(outputs)
        names += CSV_HEADER[3:]
        if self.with_temperature:
            if temp_C is None:
                raise ValueError(f"{self.path}: a run with a temperature needs it in every block")
            columns.append(np.asarray(temp_C, dtype=float)[:, None])
            names.append(TEMP_COLUMN)
        table = np.hstack(columns)
        finite = np.isfinite(table)
        if not finite.all():
            row, col = np.argwhere(~finite)[0]
            raise WriteError(f"{self.path}: not written: row {self.rows + row + 2}, column {names[col]} "
                             f"is {table[row, col]}")
        angle_cells = "%.9f,%.9f" if self.with_angles else ","
        temp_cell = ",%.4f" if self.with_temperature else ""
        np.savetxt(self._out, table, fmt=f"%.6f,{angle_cells},%.6f,%.6f,%.6f{temp_cell}")
        self.rows += len(table)

    def __exit__(self, *exc_info: Any) -> None:
        self._open.__exit__(*exc_info)
        if exc_info[0] is None:
            write_json(sidecar_path(self.path), self.meta.to_json())


def read_run(csv_path: str | Path) -> RunData:
    csv_path = Path(csv_path)
    if not csv_path.exists():
        raise RunFileError(f"{csv_path}: no such file")
    meta, blocks = read_run_blocks(csv_path)
    parts = list(blocks)
    angles = None if parts[0].angles_rad is None else np.concatenate([b.angles_rad for b in parts])
    temp = None if parts[0].temp_C is None else np.concatenate([b.temp_C for b in parts])
    return RunData(np.concatenate([b.t for b in parts]), angles, np.concatenate([b.outputs for b in parts]), meta,
                   temp)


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

    K, W0 = triple("K_nominal_mV_per_g"), triple("W0_nominal_mV")
    problem = nominal_problem(K, W0, str(doc.get("output_unit", "mV")))
    if problem is not None:
        raise RunFileError(f"{name}: {problem}")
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
    known = {"format", "R_nominal_mm", "K_nominal_mV_per_g", "W0_nominal_mV", "g_mps2", "level_check", "output_unit",
             "dropped_samples"}
    return RunMeta(
        R_nominal_mm=triple("R_nominal_mm"),
        K_nominal_mV_per_g=K,
        W0_nominal_mV=W0,
        g_mps2=number("g_mps2", doc.get("g_mps2", DEFAULT_NOMINAL.g_mps2), positive=True),
        level_check=level,
        output_unit=unit,
        extra={k: v for k, v in doc.items() if k not in known},
        dropped_samples=_dropped_samples(doc.get("dropped_samples", {}), name),
    )


def _dropped_samples(value: Any, name: str) -> dict[str, dict[str, int]]:
    """The sidecar's `dropped_samples`: stream -> reason -> how many readings."""
    if not (isinstance(value, dict) and all(isinstance(reasons, dict) and all(
            isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in reasons.values())
            for reasons in value.values())):
        raise RunFileError(f"{name}: key 'dropped_samples' must map each stream to counts by reason, "
                           f"got {value!r}")
    return {str(stream): {str(reason): n for reason, n in reasons.items()} for stream, reasons in value.items()}


def _is_finite_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


Table = tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None]  # t, angles (rad), outputs, temp_C
BLOCK_ROWS = 100_000  # rows parsed at a time: a long run is read in pieces of a few MB


def read_run_blocks(csv_path: str | Path, block_rows: int = BLOCK_ROWS) -> tuple[RunMeta, Iterator[RunData]]:
    """The sidecar, and the run's rows as RunData blocks read lazily from the file, checked as
    read_run checks them (the whole run is never in memory; each block is at most block_rows)."""
    csv_path = Path(csv_path)
    if not csv_path.exists():
        raise RunFileError(f"{csv_path}: no such file")
    meta = read_meta(sidecar_path(csv_path))
    return meta, (RunData(t, angles, outputs, meta, temp) for t, angles, outputs, temp
                  in _table_blocks(csv_path, block_rows))


def _table_blocks(path: Path, block_rows: int) -> Iterator[Table]:
    name = path.name
    with open(path, "rb") as src:
        lines = BoundedLines(src, name, RunFileError)
        first = lines.read(1)
        if not first:
            raise RunFileError(f"{name}: empty file, expected the header {','.join(CSV_HEADER)}")
        header = [h.strip() for h in first[0].rstrip("\r").split(",")]
        missing = [c for c in CSV_HEADER if c not in header]
        if missing:
            raise RunFileError(f"{name}: row 1 (header): missing column(s) {', '.join(missing)}")
        columns = _Columns(name, header)
        while block := lines.read(block_rows):
            parsed = columns.parse(block, lines.next_row - len(block))
            if parsed is not None:
                yield parsed
    if columns.last_t is None:
        raise RunFileError(f"{name}: no data rows after the header")


class _Columns:
    """Parses blocks of data lines: numpy for a clean block, row by row to name the defect otherwise;
    keeps what must hold across blocks (time increasing, angle columns filled in all rows or none)."""

    def __init__(self, name: str, header: list[str]):
        self.name = name
        self.header = header
        self.names = CSV_HEADER + ((TEMP_COLUMN,) if TEMP_COLUMN in header else ())
        self.index = [header.index(c) for c in self.names]
        self.plain = header == list(self.names)
        self.last_t: float | None = None
        self.with_angles: bool | None = None

    def parse(self, lines: list[str], row_no: int) -> Table | None:
        table = self._fast(lines) if self.plain else None
        if table is None:
            table, has_angle, numbers = self._careful(lines, row_no)
            if not len(table):
                return None
        else:
            has_angle, numbers = np.ones(len(table), dtype=bool), np.arange(row_no, row_no + len(table))
        name = self.name
        if self.with_angles is None:
            self.with_angles = bool(has_angle[0])
        mixed = has_angle != self.with_angles
        if mixed.any():
            raise RunFileError(f"{name}: row {numbers[int(np.argmax(mixed))]}: the lambda columns must be filled "
                               "in every row or in none")
        t = table[:, 0]
        seq = t if self.last_t is None else np.concatenate([[self.last_t], t])
        steps = np.diff(seq)
        if (steps <= 0).any():
            k = int(np.argmax(steps <= 0))
            later = k + 1 if self.last_t is None else k  # index in t of seq[k + 1]
            raise RunFileError(f"{name}: row {numbers[later]}, column t_s: time not strictly increasing "
                               f"({seq[k]:g} then {seq[k + 1]:g})")
        self.last_t = float(t[-1])
        angles = np.radians(table[:, 1:3]) if self.with_angles else None
        temp = table[:, 6].copy() if len(self.names) > 6 else None
        return t.copy(), angles, table[:, 3:6].copy(), temp

    def _fast(self, lines: list[str]) -> np.ndarray | None:
        """The common case, every cell filled with a finite number; anything else returns None."""
        try:
            table = np.loadtxt(lines, delimiter=",", ndmin=2)
        except ValueError:
            return None
        if table.shape[1] != len(self.names) or len(table) != len(lines) or not np.isfinite(table).all():
            return None
        return table

    def _careful(self, lines: list[str], row_no: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        name, index, header = self.name, self.index, self.header
        rows = [(n, line) for n, line in enumerate(lines, start=row_no) if line.strip()]
        table = np.full((len(rows), len(self.names)), np.nan)
        has_angle = np.zeros(len(rows), dtype=bool)
        for r, (number, line) in enumerate(rows):
            cells = _cells(name, number, line)
            if len(cells) != len(header):
                raise RunFileError(f"{name}: row {number}: {len(cells)} cells, the header has {len(header)}")
            picked = [cells[i].strip() for i in index]
            for c, cell in enumerate(picked):
                if cell == "" and c in (1, 2):
                    continue
                if cell == "" and c == 6:
                    raise RunFileError(f"{name}: row {number}, column {TEMP_COLUMN}: empty; fill it in every row "
                                       "or leave the column out")
                try:
                    value = float(cell)
                except ValueError:
                    raise RunFileError(f"{name}: row {number}, column {self.names[c]}: "
                                       f"not a number: {cell!r}") from None
                if not math.isfinite(value):
                    raise RunFileError(f"{name}: row {number}, column {self.names[c]}: {cell} is not a finite number")
                table[r, c] = value
            angle_cells = (picked[1] != "", picked[2] != "")
            if angle_cells[0] != angle_cells[1]:
                raise RunFileError(f"{name}: row {number}: one lambda column is empty and the other is not")
            has_angle[r] = angle_cells[0]
        return table, has_angle, np.array([n for n, _ in rows], dtype=int)


def _cells(name: str, number: int, line: str) -> list[str]:
    """A row's cells as the csv module splits them; a line it cannot split (a carriage return
    within a cell) is the row's defect."""
    try:
        return next(csv.reader([line]))
    except csv.Error as exc:
        raise RunFileError(f"{name}: row {number}: not a row of comma-separated cells ({exc})") from None
