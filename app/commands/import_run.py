"""`triadcal import`: another tool's text recording turned into the run format (CSV + JSON sidecar)."""
from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Literal

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.import_checks import ImportChecks
from triadcal.app.commands.import_gyro import GYRO_NAMES, add_gyro_options, gyro_block, gyro_import
from triadcal.estimator.atomic import check_outputs
from triadcal.estimator.gyro.run_writer import GyroRunWriter
from triadcal.estimator.nominal import DEFAULT_NOMINAL, Triple, as_triple, nominal_problem
from triadcal.estimator.runfile import OUTPUT_UNITS, RunMeta, RunWriter, run_outputs

COLUMN_NAMES = ("t_s", "wx", "wy", "wz", "lambda1_deg", "lambda2_deg", *GYRO_NAMES)
SKIP = "_"
DELIMITERS = {"whitespace": None, "space": None, "tab": "\t", ",": ",", "comma": ",", ";": ";", "semicolon": ";"}
COMMENT_PREFIXES = ("#", "%", "//")
Delimiter = str | None  # None: any run of whitespace, as str.split and np.loadtxt take it
DETECT: Literal[False] = False  # no --delimiter: settled on the first data line


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Read a text recording (whitespace, comma or semicolon separated; header "
                     "lines before the data are skipped, and lines starting with #, % or // "
                     "anywhere) and write the run format: OUT.csv and its JSON sidecar.")
    p.add_argument("file", type=Path, metavar="FILE")
    p.add_argument("--columns", required=True,
                   help="what the file's columns are, in order: t_s,wx,wy,wz[,lambda1_deg,lambda2_deg]"
                        f"[,gx,gy,gz] (an IMU's gyro); '{SKIP}' skips a column")
    p.add_argument("--unit", required=True, choices=OUTPUT_UNITS, help="unit of the outputs wx, wy, wz")
    p.add_argument("--g", type=float, default=DEFAULT_NOMINAL.g_mps2, help="local gravity in m/s^2 (default 9.80665)")
    p.add_argument("--delimiter", choices=sorted(DELIMITERS), help="column separator (default: detected)")
    p.add_argument("--K-nominal", dest="K_nominal", type=float, nargs="+", metavar="K",
                   help="nominal scale factor per g, one value or three (default 174 for mV; for counts: "
                        "half the range of each output's still levels in the data)")
    p.add_argument("--W0-nominal", dest="W0_nominal", type=float, nargs="+", metavar="W0",
                   help="nominal zero-g output, one value or three (default 1500 for mV; for counts: the "
                        "middle of each output's still levels in the data)")
    p.add_argument("--R-nominal-mm", dest="R_nominal_mm", type=float, nargs=3, metavar=("X", "Y", "Z"),
                   help="nominal lever arm; required with angle columns (default 0 0 0 for free-hand data)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="run.csv")
    add_gyro_options(p)
    p.set_defaults(func=run)


def parse_columns(spec: str) -> list[str]:
    names = [c.strip() for c in spec.split(",")]
    unknown = [c for c in names if c not in COLUMN_NAMES and c != SKIP]
    if unknown:
        raise CliError(f"--columns: unknown column(s) {', '.join(map(repr, unknown))}; "
                       f"use {', '.join(COLUMN_NAMES)} or '{SKIP}'")
    named = [c for c in names if c != SKIP]
    doubled = sorted({c for c in named if named.count(c) > 1})
    if doubled:
        raise CliError(f"--columns: {', '.join(doubled)} given more than once")
    missing = [c for c in COLUMN_NAMES[:4] if c not in named]
    if missing:
        raise CliError(f"--columns: missing {', '.join(missing)}")
    if ("lambda1_deg" in named) != ("lambda2_deg" in named):
        raise CliError("--columns: give both lambda1_deg and lambda2_deg, or neither")
    return names


def _detect_delimiter(line: str) -> Delimiter:
    return ";" if ";" in line else "," if "," in line else None


BLOCK_LINES = 100_000  # lines parsed at a time: a long recording is never in memory whole


def read_table(path: Path, n_columns: int, delimiter: Delimiter | Literal[False],
               block_lines: int = BLOCK_LINES) -> Iterator[np.ndarray]:
    """The numeric rows (first n_columns cells of each) in blocks, skipping header lines before the data."""
    if not path.exists():
        raise CliError(f"{path}: no such file")
    started = False
    settled: Delimiter = None  # the data lines' separator, once the first of them is found
    block: list[tuple[int, str]] = []
    try:
        with open(path) as src:
            for number, line in enumerate(src, start=1):
                text = line.strip()
                if not text or text.startswith(COMMENT_PREFIXES):
                    continue
                if not started:
                    # header lines may be separated differently: settle on the first data line
                    guess = _detect_delimiter(text) if delimiter is DETECT else delimiter
                    if _values(text, n_columns, guess) is None:
                        continue  # a header line
                    started, settled = True, guess
                block.append((number, text))
                if len(block) == block_lines:
                    yield _parse_block(path, block, n_columns, settled)
                    block = []
    except UnicodeDecodeError:
        raise CliError(f"{path.name}: not a text file") from None
    if block:
        yield _parse_block(path, block, n_columns, settled)
    if not started:
        raise CliError(f"{path.name}: no data lines with {n_columns} numeric columns")


def _values(text: str, n_columns: int, delimiter: Delimiter) -> list[float] | None:
    cells = [c.strip() for c in text.split(delimiter)]
    try:
        values = [float(c) for c in cells[:n_columns]]
    except ValueError:
        return None
    return values if len(values) == n_columns else None


def _parse_block(path: Path, block: list[tuple[int, str]], n_columns: int, delimiter: Delimiter) -> np.ndarray:
    """numpy for a clean block; line by line, to name the defect, otherwise."""
    try:
        table = np.loadtxt([text for _, text in block], delimiter=delimiter, usecols=range(n_columns), ndmin=2)
        if len(table) == len(block) and np.isfinite(table).all():
            return table
    except ValueError:
        pass
    rows = []
    for number, text in block:
        values = _values(text, n_columns, delimiter)
        if values is None:
            cells = text.split(delimiter)
            if _values(text, len(cells[:n_columns]), delimiter) is None:
                raise CliError(f"{path.name}: line {number}: not a number in {text[:60]!r}")
            raise CliError(f"{path.name}: line {number}: {len(cells)} columns, --columns names {n_columns}")
        if not all(math.isfinite(v) for v in values):
            raise CliError(f"{path.name}: line {number}: a value is not finite in {text[:60]!r}")
        rows.append(values)
    return np.array(rows)


def _triple(values: Sequence[float] | None, name: str, default: Triple) -> Triple:
    if values is None:
        return default
    if len(values) == 1:
        values = [values[0]] * 3
    if len(values) != 3:
        raise CliError(f"--{name}: give one value or three, not {len(values)}")
    return as_triple(values)


def _nominal_from(checks: ImportChecks) -> tuple[Triple, Triple]:
    constant = checks.constant()
    if constant:
        raise CliError(f"--unit counts without --K-nominal/--W0-nominal: the nominal cannot be taken from the data, "
                       f"{', '.join(constant)} is constant; give the datasheet's --K-nominal and --W0-nominal")
    return checks.nominal_from_data()


def run(args: argparse.Namespace) -> int:
    names = parse_columns(args.columns)
    with_angles = "lambda1_deg" in names
    if args.g <= 0:
        raise CliError(f"--g must be positive, got {args.g:g}")
    # counts have no default datasheet: without one the nominal comes from the data (the scalar method needs none)
    from_data = args.unit == "counts" and (args.K_nominal is None or args.W0_nominal is None)
    if with_angles and args.R_nominal_mm is None:
        raise CliError("with angle columns give the stand's nominal lever arm --R-nominal-mm X Y Z")
    K = _triple(args.K_nominal, "K-nominal", DEFAULT_NOMINAL.K)
    W0 = _triple(args.W0_nominal, "W0-nominal", DEFAULT_NOMINAL.W0)
    problem = nominal_problem(K, W0, args.unit)
    if problem is not None:
        raise CliError(f"--{problem.field}-nominal: {problem}")
    gyro = gyro_import(args, names)

    check_outputs(run_outputs(args.output, "-o"), [("FILE", args.file)])
    delimiter = DETECT if args.delimiter is None else DELIMITERS[args.delimiter]
    meta = RunMeta(R_nominal_mm=tuple(args.R_nominal_mm or (0.0, 0.0, 0.0)), K_nominal_mV_per_g=K,
                   W0_nominal_mV=W0, g_mps2=args.g, output_unit=args.unit,
                   extra={"imported_from": args.file.name, "columns": args.columns})
    rows: int = 0
    first_t: float | None = None
    last_t: float | None = None
    checks = ImportChecks(None if from_data else K, None if from_data else W0, args.unit, args.file.name)
    writer: RunWriter | GyroRunWriter = (RunWriter(args.output, meta, with_angles=with_angles) if gyro is None else
                                         GyroRunWriter(args.output, meta, gyro.spec, with_angles=with_angles))
    with writer:
        for table in read_table(args.file, len(names), delimiter):
            col = {name: table[:, k] for k, name in enumerate(names) if name != SKIP}
            t = col["t_s"]
            seq = t if last_t is None else np.concatenate([[last_t], t])
            steps = np.diff(seq)
            if (steps <= 0).any():
                k = int(np.argmax(steps <= 0))
                raise CliError(f"{args.file.name}: data row {rows + k + (2 if last_t is None else 1)}: time not "
                               f"strictly increasing ({seq[k]:g} then {seq[k + 1]:g})")
            outputs = np.column_stack([col["wx"], col["wy"], col["wz"]])
            angles = np.radians(np.column_stack([col["lambda1_deg"], col["lambda2_deg"]])) if with_angles else None
            checks.add(col)  # before the block is written: a cell no triad reads stops the import
            if isinstance(writer, GyroRunWriter) and gyro is not None:
                writer.write(t, angles, outputs, gyro_block(col, gyro))
            elif isinstance(writer, RunWriter):
                writer.write(t, angles, outputs)
            first_t = float(t[0]) if first_t is None else first_t
            rows, last_t = rows + len(t), float(t[-1])
        if from_data:
            K_data, W0_data = _nominal_from(checks)
            writer.meta = replace(meta, K_nominal_mV_per_g=K_data, W0_nominal_mV=W0_data)
    for warning in checks.warnings():
        print(f"warning: {args.file.name}: {warning}", file=sys.stderr)
    if from_data:
        print(f"note: no --K-nominal/--W0-nominal for counts: taken from the data (half the range and the middle "
              f"of each output's still levels): K {', '.join(f'{k:.6g}' for k in K_data)} counts/g, "
              f"W0 {', '.join(f'{w:.6g}' for w in W0_data)}"
              " counts; deviations are against these (the scalar method needs no nominal)")
    assert first_t is not None and last_t is not None  # read_table raises on a file without data
    duration = last_t - first_t
    rate = (rows - 1) / duration if rows > 1 else float("nan")
    print(f"wrote {args.output} and {args.output.with_suffix('.json').name}: {rows} samples, "
          f"{duration:.1f} s at {rate:.1f} Hz, outputs in {args.unit}"
          + ("" if with_angles else ", no angle readings (free-hand data)"))
    return 0
