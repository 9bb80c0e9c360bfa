"""`triadcal calibrate --triad gyro|both`: the gyro triad of an IMU run (METHOD.md section 11), its
own result file (gyro-triad-result/1) written with --gyro-output.

The gyro's method follows from the run: with angle readings the rate-table method (the classic
least squares over every sample, estimator/gyro/rate_table.py), without them the free-hand
method (imu_tk's, estimator/gyro/free_hand.py, which calibrates the accelerometers by the scalar
method first).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.estimator.atomic import Named
from triadcal.estimator.gyro.free_hand import calibrate_free_hand
from triadcal.estimator.gyro.rate_table import calibrate_rate_table
from triadcal.estimator.gyro.results import GyroResult, GyroUncertainty, flat
from triadcal.estimator.gyro.runfile import GyroRun, GyroSpec, gyro_columns, read_gyro_run
from triadcal.estimator.jsonfile import first_non_finite
from triadcal.estimator.model import AXES

TRIADS = ("accel", "gyro", "both")
FREE_HAND = "free-hand"
# The options only the accelerometers' methods take: (flag, dest).
ACCEL_ONLY = (("--levelling-from", "levelling_from"), ("--track", "track"), ("--nonlinearity", "nonlinearity"),
              ("--angle-offset-ms", "angle_offset_ms"), ("--detector", "detector"))


def add_triad_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("the triad (an IMU run: gx_, gy_, gz_ columns)")
    g.add_argument("--triad", choices=TRIADS, default="accel",
                   help="calibrate the accelerometers (default), the gyro, or both; the gyro by the rate-table "
                        "method on a run with angle readings, by the free-hand method (imu_tk's) without")
    g.add_argument("--gyro-output", type=Path, metavar="gyro.json",
                   help="write the gyro's result here (gyro-triad-result/1); -o stays the accelerometers'")


def with_gyro(args: argparse.Namespace) -> bool:
    """Whether the gyro is calibrated; the options that do not fit the triads asked refused in one line."""
    if args.triad == "accel":
        if args.gyro_output is not None:
            raise CliError("--gyro-output writes the gyro's result; add --triad gyro or --triad both")
        if args.method is None:
            raise CliError("--method is required for the accelerometers (static, scalar or dynamic)")
        return False
    if args.run_csv.is_dir():
        raise CliError(f"--triad {args.triad} takes one run; {args.run_csv.name} is a session folder")
    if args.triad == "both":
        if args.method is None:
            raise CliError("--triad both: give the accelerometers' --method (scalar on a run without angle readings)")
        return True
    if args.method is not None:
        raise CliError("--method names the accelerometers' method; --triad gyro takes the gyro's from the run "
                       "(rate-table with angle readings, free-hand without)")
    if args.output is not None:
        raise CliError("-o writes the accelerometers' result; with --triad gyro name the gyro's with --gyro-output")
    for flag, dest in ACCEL_ONLY:
        if getattr(args, dest, None) not in (None, False):
            raise CliError(f"{flag} applies to the accelerometers' methods; --triad gyro takes none of it")
    return True


def gyro_output(args: argparse.Namespace) -> list[Named]:
    return [] if args.gyro_output is None else [("--gyro-output", args.gyro_output)]


def calibrate_gyro_run(path: Path, accel_method: str | None) -> tuple[GyroResult, GyroSpec]:
    """The gyro's result from the run at path, by the method its data allow, and its datasheet."""
    imu = read_gyro_run(path)
    if imu.gyro is None or imu.spec is None:
        raise CliError(f"{path.name}: no gyro columns ({','.join(gyro_columns(imu.run.meta.output_unit))}); "
                       "calibrate the accelerometers with --triad accel, or import the gyro (--gyro-columns)")
    if imu.run.angles_rad is not None:
        return calibrate_rate_table(imu), imu.spec
    if accel_method not in (None, "scalar"):
        raise CliError(f"{path.name}: no angle readings: the free-hand gyro method calibrates the accelerometers "
                       "by the scalar method; use --method scalar")
    return _free_hand(imu), imu.spec


def _free_hand(imu: GyroRun) -> GyroResult:
    assert imu.gyro is not None and imu.spec is not None
    # The nominal scale only starts imu_tk's fit; the mean of the three is as good a start as each.
    calibration = calibrate_free_hand(imu.run, imu.gyro, float(np.mean(imu.spec.Kg_nominal_per_dps)))
    sigma = flat(calibration.gyro.sigma)
    budget = {name: GyroUncertainty(sigma[name]) for name in flat(calibration.gyro.params)}
    note = (f"free-hand (imu_tk's method): {calibration.gyro.transitions} rotations between {len(calibration.dwells)} "
            "still dwells; type A: the fit's scatter, the bias's mean and the accelerometers' scalar fit; "
            "Mg in that fit's frame; Gs not estimated")
    run = imu.run
    return GyroResult(FREE_HAND, calibration.gyro.params, budget, run.meta.output_unit, note, run.duration_s,
                      run.samples)


def print_gyro_result(result: GyroResult, spec: GyroSpec, name: str) -> None:
    """value ± u per parameter, the scale's and bias's deviation from the datasheet; refuses a NaN."""
    bad = first_non_finite(result.to_json())
    if bad is not None:
        raise CliError(f"{name}: the gyro's {result.method} method gave {bad}; no gyro result written")
    unit = result.output_unit
    values, sigma = flat(result.params), flat(result.sigma())
    units = {"Kg": f"{unit}/(deg/s)", "B": unit, "Gs": "(deg/s)/g"}
    print(f"gyro triad, {result.method} method ({result.samples} samples, {result.duration_s:.1f} s)")
    for key, value in values.items():
        part = key.split("_")[0]
        line = f"  {key:8s} {value:+.6g} ± {sigma[key]:.2g} {units.get(part, 'arcmin')}"
        if part in ("Kg", "B"):
            axis = AXES.index(key[-1])
            nominal = (spec.Kg_nominal_per_dps if part == "Kg" else spec.B_nominal)[axis]
            line += (f"  ({(value / nominal - 1) * 100:+.3f} % of nominal)" if part == "Kg" else
                     f"  (bias {(value - nominal) / values[f'Kg_{key[-1]}']:+.4f} deg/s)")
        print(line)
    print(f"  {result.note}")


def report_gyro(args: argparse.Namespace, result: GyroResult, spec: GyroSpec) -> None:
    """Print and (with --gyro-output) write the gyro's result."""
    print_gyro_result(result, spec, args.run_csv.name)
    if args.gyro_output is not None:
        result.save(args.gyro_output)
        print(f"wrote {args.gyro_output}")
