"""`triadcal import`'s gyro: the columns gx,gy,gz named in --columns become the run's gx_<unit>..gz_<unit>
columns and the sidecar's gyro block (METHOD.md section 11).

A gyro in the outputs' own unit (mV, counts) is kept as it is, with its datasheet's nominal scale and
bias (--gyro-Kg-nominal, --gyro-B-nominal). One already in deg/s or rad/s is written in deg/s (rad/s
converted) with the nominal scale 1 per deg/s and bias 0: the columns keep the run's unit word, the
sidecar's nominal says what one unit is.
"""
from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.estimator.gyro.run_writer import DPS_SPEC
from triadcal.estimator.gyro.runfile import GyroSpec
from triadcal.estimator.runfile import OUTPUT_UNITS

GYRO_NAMES = ("gx", "gy", "gz")
RATE_UNITS = {"deg/s": 1.0, "rad/s": float(np.degrees(1.0))}


def add_gyro_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("a gyro triad (gx,gy,gz in --columns)")
    g.add_argument("--gyro-unit", choices=(*OUTPUT_UNITS, *RATE_UNITS),
                   help="unit of the gyro columns (default: the outputs' --unit); deg/s and rad/s are written in deg/s")
    g.add_argument("--gyro-Kg-nominal", dest="gyro_Kg_nominal", type=float, nargs="+", metavar="KG",
                   help="the gyro's nominal scale, output units per deg/s, one value or three (a gyro in mV or counts)")
    g.add_argument("--gyro-B-nominal", dest="gyro_B_nominal", type=float, nargs="+", metavar="B",
                   help="the gyro's nominal bias, output units, one value or three (a gyro in mV or counts)")


@dataclass(frozen=True)
class GyroImport:
    spec: GyroSpec
    to_written: float   # the factor from the file's cells to the run's


def _three(values: Sequence[float], flag: str) -> tuple[float, float, float]:
    given = list(values)
    if len(given) not in (1, 3) or not np.isfinite(given).all():
        raise CliError(f"{flag}: give one finite value or three, not {given}")
    a, b, c = given * 3 if len(given) == 1 else given
    return float(a), float(b), float(c)


def gyro_import(args: argparse.Namespace, names: list[str]) -> GyroImport | None:
    """What the gyro columns need, checked before any work; None when --columns names none."""
    named = [n for n in GYRO_NAMES if n in names]
    options = [flag for flag, value in (("--gyro-unit", args.gyro_unit), ("--gyro-Kg-nominal", args.gyro_Kg_nominal),
                                        ("--gyro-B-nominal", args.gyro_B_nominal)) if value is not None]
    if not named:
        if options:
            raise CliError(f"{options[0]}: --columns names no gyro; add gx,gy,gz where the file holds them")
        return None
    if len(named) < 3:
        raise CliError(f"--columns: give all of gx, gy, gz, or none (got {', '.join(named)})")
    unit = args.gyro_unit or args.unit
    if unit in RATE_UNITS:
        if args.gyro_Kg_nominal is not None or args.gyro_B_nominal is not None:
            raise CliError(f"--gyro-unit {unit}: the gyro is written in deg/s with the nominal 1 per deg/s and 0; "
                           "drop --gyro-Kg-nominal and --gyro-B-nominal")
        return GyroImport(DPS_SPEC, RATE_UNITS[unit])
    if unit != args.unit:
        raise CliError(f"--gyro-unit {unit}: the run's gyro columns share the outputs' unit (--unit {args.unit}); "
                       f"give {args.unit}, deg/s or rad/s")
    if args.gyro_Kg_nominal is None or args.gyro_B_nominal is None:
        raise CliError(f"a gyro in {unit} needs its datasheet: --gyro-Kg-nominal ({unit} per deg/s) and "
                       f"--gyro-B-nominal ({unit})")
    kg = _three(args.gyro_Kg_nominal, "--gyro-Kg-nominal")
    if min(kg) <= 0:
        raise CliError(f"--gyro-Kg-nominal: a scale must be positive, got {', '.join(f'{k:g}' for k in kg)}")
    return GyroImport(GyroSpec(kg, _three(args.gyro_B_nominal, "--gyro-B-nominal")), 1.0)


def gyro_block(col: dict[str, np.ndarray], gyro: GyroImport) -> np.ndarray:
    block: np.ndarray = np.column_stack([col[n] for n in GYRO_NAMES]) * gyro.to_written
    return block
