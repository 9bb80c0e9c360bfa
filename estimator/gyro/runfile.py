"""The run format's gyro columns and sidecar blocks (METHOD.md section 11), around estimator/runfile.py.

A run may carry `gx_<unit>,gy_<unit>,gz_<unit>` (the unit word of its `wx_` columns' output_unit)
and the sidecar `"gyro": {"Kg_nominal_per_dps": [..3], "B_nominal": [..3]}`, and `"site"`. The
accelerometer part is read by estimator/runfile.py as before (it ignores columns it does not
know); a run without gyro columns reads as a GyroRun whose gyro is None.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import WriteError, atomic_open
from ..bounded_lines import BoundedLines
from ..errors import InputError
from ..jsonfile import write_json
from ..runfile import BLOCK_ROWS, CSV_HEADER, TEMP_COLUMN, RunData, RunFileError, RunMeta, read_run, sidecar_path
from .model import Site

GYRO_KEY, SITE_KEY = "gyro", "site"


def gyro_columns(unit: str) -> tuple[str, str, str]:
    return (f"gx_{unit}", f"gy_{unit}", f"gz_{unit}")


@dataclass(frozen=True)
class GyroSpec:
    """The gyro's datasheet as the sidecar states it: scale per deg/s and bias, in output units."""

    Kg_nominal_per_dps: tuple[float, ...]
    B_nominal: tuple[float, ...]

    def to_json(self) -> dict[str, list[float]]:
        return {"Kg_nominal_per_dps": list(self.Kg_nominal_per_dps), "B_nominal": list(self.B_nominal)}

    @classmethod
    def from_json(cls, doc: Any, name: str) -> GyroSpec:
        if not isinstance(doc, dict):
            raise RunFileError(f"{name}: key 'gyro' must be an object with Kg_nominal_per_dps and B_nominal")
        kg, bias = (_triple(doc, key, name) for key in ("Kg_nominal_per_dps", "B_nominal"))
        if not all(k > 0 for k in kg):
            raise RunFileError(f"{name}: key 'gyro.Kg_nominal_per_dps' must hold positive scale factors, got {kg}")
        return cls(kg, bias)


def _triple(doc: dict[str, Any], key: str, name: str) -> tuple[float, ...]:
    value = doc.get(key)
    if not (isinstance(value, list) and len(value) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        raise RunFileError(f"{name}: key 'gyro.{key}' must be a list of three finite numbers, got {value!r}")
    return tuple(float(v) for v in value)


def site_from_json(doc: Any, name: str) -> Site | None:
    if doc is None:
        return None
    try:
        return Site(float(doc["latitude_deg"]), float(doc["zeta_azimuth_deg"]))
    except (TypeError, KeyError, ValueError):
        raise RunFileError(f"{name}: key 'site' must be an object with latitude_deg and zeta_azimuth_deg, "
                           f"got {doc!r}") from None
    except InputError as exc:
        raise RunFileError(f"{name}: {exc}") from None


@dataclass(frozen=True)
class GyroRun:
    """A run and its gyro: outputs (n, 3) in the run's output unit, or None for an accelerometer run."""

    run: RunData
    gyro: np.ndarray | None
    spec: GyroSpec | None
    site: Site | None = None


def read_gyro_run(csv_path: str | Path) -> GyroRun:
    """The run as estimator/runfile.py reads it, and its gyro columns and sidecar blocks."""
    csv_path = Path(csv_path)
    run = read_run(csv_path)
    name = sidecar_path(csv_path).name
    spec_doc = run.meta.extra.get(GYRO_KEY)
    site = site_from_json(run.meta.extra.get(SITE_KEY), name)
    gyro = _read_gyro_columns(csv_path, gyro_columns(run.meta.output_unit), run.samples)
    if gyro is None and spec_doc is None:
        return GyroRun(run, None, None, site)
    if gyro is None:
        raise RunFileError(f"{csv_path.name}: the sidecar has a 'gyro' block but the run has no columns "
                           f"{','.join(gyro_columns(run.meta.output_unit))}; add them or remove the block")
    if spec_doc is None:
        raise RunFileError(f"{name}: the run has gyro columns but the sidecar no 'gyro' block; add "
                           "\"gyro\": {\"Kg_nominal_per_dps\": [..3], \"B_nominal\": [..3]}")
    return GyroRun(run, gyro, GyroSpec.from_json(spec_doc, name), site)


def _read_gyro_columns(path: Path, names: tuple[str, str, str], rows: int) -> np.ndarray | None:
    with open(path, "rb") as src:
        lines = BoundedLines(src, path.name, RunFileError)
        header = [h.strip() for h in lines.read(1)[0].rstrip("\r").split(",")]
        present = [n for n in names if n in header]
        if not present:
            return None
        if len(present) < 3:
            missing = ", ".join(n for n in names if n not in header)
            raise RunFileError(f"{path.name}: row 1 (header): gyro column(s) {missing} missing beside {present}")
        index = [header.index(n) for n in names]
        blocks = []
        while block := lines.read(BLOCK_ROWS):
            blocks.append(_parse_block(path.name, block, index, names, lines.next_row - len(block)))
    gyro = np.concatenate(blocks) if blocks else np.empty((0, 3))
    if len(gyro) != rows:   # read_run skipped the same blank lines, so a mismatch is a defect of ours
        raise RunFileError(f"{path.name}: {len(gyro)} gyro rows beside {rows} samples")
    return gyro


def _parse_block(name: str, block: list[str], index: list[int], names: tuple[str, ...], first_row: int) -> np.ndarray:
    rows = []
    for number, line in enumerate(block, start=first_row):
        if not line.strip():
            continue
        cells = line.rstrip("\r").split(",")
        rows.append([_cell(name, number, column, cells[i] if i < len(cells) else "")
                     for i, column in zip(index, names)])
    return np.array(rows, dtype=float).reshape(-1, 3)


def _cell(name: str, number: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise RunFileError(f"{name}: row {number}, column {column}: not a finite number ({text.strip()!r}); "
                           "fill every gyro cell with one")
    return value


def with_gyro_blocks(meta: RunMeta, spec: GyroSpec, site: Site | None) -> RunMeta:
    """The sidecar's metadata carrying the gyro's datasheet and, where known, the site."""
    extra = {k: v for k, v in meta.extra.items() if k not in (GYRO_KEY, SITE_KEY)}
    extra[GYRO_KEY] = spec.to_json()
    if site is not None:
        extra[SITE_KEY] = site.to_json()
    return dataclasses.replace(meta, extra=extra)


def write_gyro_run(csv_path: str | Path, imu: GyroRun) -> None:
    """The CSV with the gyro columns after the outputs, then its sidecar, each atomically; a
    non-finite cell is refused naming its row and column before the file appears."""
    if imu.gyro is None or imu.spec is None:
        raise WriteError(f"{csv_path}: not written: a gyro run needs its outputs and its 'gyro' block")
    path, run = Path(csv_path), imu.run
    header = [*CSV_HEADER, *gyro_columns(run.meta.output_unit)]
    columns, names = [run.t[:, None]], [CSV_HEADER[0]]
    if run.angles_rad is not None:   # else the lambda cells stay empty (free-hand data)
        columns.append(np.degrees(run.angles_rad))
        names += CSV_HEADER[1:3]
    columns += [run.outputs, imu.gyro]
    names += header[3:]
    if run.temp_C is not None:
        header.append(TEMP_COLUMN)
        columns.append(run.temp_C[:, None])
        names.append(TEMP_COLUMN)
    table = np.hstack(columns)
    bad = np.argwhere(~np.isfinite(table))
    if len(bad):
        row, col = bad[0]
        raise WriteError(f"{path}: not written: row {row + 2}, column {names[col]} is {table[row, col]}")
    angle_cells = "%.9f,%.9f" if run.angles_rad is not None else ","
    temp_cell = ",%.4f" if run.temp_C is not None else ""
    with atomic_open(path, newline="") as out:
        out.write(",".join(header) + "\n")
        np.savetxt(out, table, fmt=f"%.6f,{angle_cells}" + ",%.6f" * 6 + temp_cell)
    write_json(sidecar_path(path), with_gyro_blocks(run.meta, imu.spec, imu.site).to_json())
