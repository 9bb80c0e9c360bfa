"""`triadcal calibrate`: run one method on a run file, print the result table, write the result JSON."""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from triadcal.app.commands.calibrate_gyro import (
    add_triad_options,
    calibrate_gyro_run,
    gyro_output,
    report_gyro,
    with_gyro,
)
from triadcal.app.commands.errors import CliError
from triadcal.app.commands.terminal_progress import TerminalProgress
from triadcal.app.commands.verdict_options import add_requirement_options, coverage_k, requirement_from
from triadcal.app.session.formats import RUN, SESSION, expect, load_result
from triadcal.estimator.atomic import Named, check_outputs
from triadcal.estimator.dwell import CalibrationInputError, describe
from triadcal.estimator.jsonfile import first_non_finite
from triadcal.estimator.methods import DWELL_DETECTION, METHODS, Method
from triadcal.estimator.plausibility import check_run
from triadcal.estimator.runfile import read_run, run_files
from triadcal.estimator.tables import budget_table, result_table, verdict_table
from triadcal.estimator.verdict import judge

if TYPE_CHECKING:
    from triadcal.estimator.dynamic.calibrator import AnySamples
    from triadcal.estimator.levelling import StandCorrection
    from triadcal.estimator.requirements import StandRequirements
    from triadcal.estimator.results import CalibrationResult
    from triadcal.estimator.runfile import RunMeta


def _correction(path: Path) -> StandCorrection:
    """The stand's errors of a dynamic result, to correct the static fit with."""
    from triadcal.estimator.levelling import LevellingSourceError, StandCorrection
    from triadcal.estimator.results import ResultFileError
    try:
        return StandCorrection.from_result(load_result(path, "--levelling-from"), f"dynamic run {path.name}")
    except (ResultFileError, LevellingSourceError) as exc:
        raise CliError(f"--levelling-from: {exc}") from None


# Dwell-detection options of the static and scalar methods: (flag, keyword, type, help).
DWELL_OPTIONS = (
    ("--min-dwell-s", "min_dwell_s", float, "shortest dwell kept (default 5 s, or half the dwell of the plan "
                                            "the sidecar names; without angle readings 0.5 s)"),
    ("--settle-s", "settle_s", float, "time dropped after each move, with angle readings (default 1 s, or a "
                                      "quarter of the plan's dwell)"),
    ("--tolerance-deg", "tolerance_deg", float, "how still the angle readings must be (default 0.01 deg)"),
    ("--init-still-s", "init_still_s", float, "initial still period that sets the threshold, without angle "
                                              "readings (default 30 s)"),
    ("--window-samples", "window_samples", int, "moving-variance window, without angle readings (default 101)"),
    ("--threshold-multiplier", "threshold_multiplier", float,
     "still threshold in multiples of the initial variance (scalar default: sweep 2..10)"),
    ("--trim-s", "trim_s", float, "time dropped at both ends of each dwell, without angle readings "
                                  "(default 1 s, at most a fifth of the dwell; imu_tk: 0)"),
    ("--first-samples", "first_samples", int, "use only the first N samples of each dwell"),
)
# The dynamic method's: (flag, keyword).
FILTER_OPTIONS = (("--angle-offset-ms", "angle_offset_ms"), ("--track", "track"), ("--nonlinearity", "nonlinearity"))


def _dynamic_from_file(path: Path, options: dict[str, Any]) -> tuple[RunMeta, CalibrationResult]:
    """The dynamic method on the run file read block by block, twice (live pass, refinement): a run
    of hours is never in memory whole. Each block is checked for plausibility on the first pass."""
    from triadcal.estimator.checked_blocks import CheckedBlocks
    from triadcal.estimator.dynamic import DynamicOptions, TimingError
    from triadcal.estimator.dynamic.calibrator import calibrate_dynamic_blocks

    options_ = DynamicOptions(nonlinearity=options.get("nonlinearity", False),
                              angle_offset_ms=options.get("angle_offset_ms") or 0.0)
    with TerminalProgress(f"dynamic method on {path.name}", "samples") as progress:
        blocks = CheckedBlocks(path, warn=lambda warning: progress.write(f"warning: {path.name}: {warning}"))
        passes = 2 if options_.refine else 1
        each_pass = blocks.with_temperature
        counted = _counted(each_pass, progress, passes * _data_rows(path)) if progress.shown else each_pass
        try:
            return blocks.meta, calibrate_dynamic_blocks(blocks.meta, counted, options_, track_csv=options.get("track"))
        except TimingError as exc:
            raise CalibrationInputError(str(exc)) from None


def _data_rows(path: Path) -> int:
    """The rows after the header, the progress bar's whole: counted as bytes, about 1.5 s a GB
    where the filter takes some 20 min."""
    lines, last = 0, b"\n"
    with open(path, "rb") as src:
        while chunk := src.read(1 << 20):
            lines, last = lines + chunk.count(b"\n"), chunk[-1:]
    return lines + (last != b"\n") - 1


def _counted(blocks: Callable[[], Iterable[AnySamples]], progress: TerminalProgress,
             total: int) -> Callable[[], Iterator[AnySamples]]:
    """blocks in the filter's own steps (a file's block is ten of them), each pass telling the
    progress bar how many samples the passes have read."""
    from triadcal.estimator.dynamic.calibrator import BLOCK_SAMPLES

    done = 0

    def each_pass() -> Iterator[AnySamples]:
        nonlocal done
        for block in blocks():
            t = block[0]
            for start in range(0, len(t), BLOCK_SAMPLES):
                piece = slice(start, start + BLOCK_SAMPLES)
                # The block's own shape, with or without temp_C.
                yield tuple(None if column is None else column[piece] for column in block)  # type: ignore[misc]
                done += len(t[piece])
                progress(done, total)

    return each_pass


def _warn(path: Path, warnings: list[str]) -> None:
    for warning in warnings:
        print(f"warning: {path.name}: {warning}", file=sys.stderr)


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Run the static, scalar or dynamic method on RUN.csv (with its JSON sidecar), "
                     "print value ± sigma, unit and the deviation from nominal, and write the "
                     "result JSON with -o.")
    p.add_argument("run_csv", type=Path, metavar="RUN.csv",
                   help="a run, or a session folder (session.json and one run per module)")
    p.add_argument("--method", choices=sorted(m.name for m in METHODS.values() if m.calibrator),
                   help="the accelerometers' method (required but with --triad gyro)")
    p.add_argument("-o", "--output", type=Path, metavar="result.json",
                   help="write the result here; for a session a folder: OUTDIR/<serial>.json per module "
                        "and, for the dynamic method, OUTDIR/stand.json (the shared stand errors)")
    g = p.add_argument_group("dwell detection (static and scalar)")
    for flag, dest, kind, text in DWELL_OPTIONS:
        g.add_argument(flag, dest=dest, type=kind, help=text)
    g.add_argument("--detector", choices=("auto", "angles", "signal"),
                   help="scalar: find dwells from the angle readings or from the outputs alone (default auto)")
    p.add_argument("--levelling-from", type=Path, metavar="DYNAMIC.json",
                   help="static: correct for the stand's dpsi, dtheta_c and dlambda2 as this dynamic result "
                        "(same stand) estimated them; their covariance enters the uncertainty")
    g = p.add_argument_group("dynamic method")
    g.add_argument("--track", "--history", dest="track", type=Path, metavar="track.csv",
                   help="write the estimate track: value and sigma of every parameter per filter step "
                        "(--history is the old name)")
    g.add_argument("--nonlinearity", action="store_true",
                   help="also estimate the nonlinearity / cross-coupling K_ij (1/g): 9 more parameters")
    g.add_argument("--angle-offset-ms", type=float,
                   help="the offset the filter starts from (METHOD.md 9), when it is known to be large")
    add_requirement_options(p)
    add_triad_options(p)
    p.set_defaults(func=run)


def _the(methods: list[Method]) -> str:
    """'the scalar method', 'the static and scalar methods'."""
    return f"the {' and '.join(m.name for m in methods)} method{'s' if len(methods) > 1 else ''}"


def _taking(options: set[str] | frozenset[str]) -> list[Method]:
    """The methods that take any of these options."""
    return [m for m in METHODS.values() if m.options & options]


def _dwell_options(args: argparse.Namespace, method: Method) -> dict[str, Any]:
    """The dwell-detection options set, each checked; those of the outputs alone refused where the
    method finds its dwells from the angle readings only."""
    options = {"detector": args.detector} if getattr(args, "detector", None) is not None else {}
    for flag, dest, _, _ in DWELL_OPTIONS:
        value = getattr(args, dest, None)
        if value is not None:
            if dest == "first_samples" and value < 2:
                raise CliError(f"{flag} must be at least 2, got {value:g}")
            if value < 0 or (value == 0 and dest != "trim_s"):
                raise CliError(f"{flag} must be {'zero or ' if dest == 'trim_s' else ''}positive, got {value:g}")
            options[dest] = value
    refused = [key for key in options if key not in method.options]
    if refused and method.options & DWELL_DETECTION:
        raise CliError(f"--{refused[0].replace('_', '-')} applies to {_the(_taking({refused[0]}))} only: "
                       f"the {method.name} method finds its dwells from the angle readings")
    return options


def levelling_input(args: argparse.Namespace) -> list[Named]:
    return [] if args.levelling_from is None else [("--levelling-from", args.levelling_from)]


def with_method_options(args: argparse.Namespace, method: Method, options: dict[str, Any]) -> dict[str, Any]:
    """The dwell-detection options and the rest the command line sets for the method (its row's
    options), refusing what does not apply to it."""
    options = dict(options)
    if args.levelling_from is not None:
        if "correction" not in method.options:
            takers = _taking({"correction"})
            raise CliError(f"--levelling-from corrects {_the(takers)}; use it with "
                           + " or ".join(f"--method {m.name}" for m in takers))
        options["correction"] = _correction(args.levelling_from)
    if options.keys() - method.options:
        raise CliError(f"the dwell-detection options apply to {_the(_taking(DWELL_DETECTION))} only")
    for flag, key in FILTER_OPTIONS:
        value = getattr(args, key)
        if key in method.options:
            options[key] = value
        elif value is not None and value is not False:
            raise CliError(f"{flag} applies to {_the(_taking({key}))} only")
    return options


def run(args: argparse.Namespace) -> int:
    gyro = with_gyro(args)
    if args.triad == "gyro":
        check_outputs(gyro_output(args), run_files(args.run_csv, "RUN.csv"))
        report_gyro(args, *calibrate_gyro_run(args.run_csv, None))
        return 0
    method = METHODS[args.method]
    options = _dwell_options(args, method)
    requirement, k = requirement_from(args), coverage_k(args)
    expect(args.run_csv, RUN, SESSION)
    if args.run_csv.is_dir():
        from triadcal.app.commands.calibrate_session import run_session
        return run_session(args, method, options, requirement, k)
    check_outputs([(flag, path) for flag, path in (("-o", args.output), ("--track", args.track)) if path is not None]
                  + gyro_output(args), [*run_files(args.run_csv, "RUN.csv"), *levelling_input(args)])
    options = with_method_options(args, method, options)
    # The gyro first: a run without its columns is refused before the accelerometers' work.
    gyro_result = calibrate_gyro_run(args.run_csv, args.method) if gyro else None
    try:
        if args.method == "dynamic":   # its own reader: block by block
            meta, result = _dynamic_from_file(args.run_csv, options)
        else:
            meta, result = run_method(args.method, args.run_csv, options)
    except CalibrationInputError as exc:
        raise CliError(f"{args.run_csv.name}: {exc}") from None
    print_result(result, meta, args.run_csv.name, requirement, k)
    if args.track is not None:
        print(f"wrote {args.track}")
    if args.output:
        result.save(args.output)
        print(f"wrote {args.output}")
    if gyro_result is not None:
        report_gyro(args, *gyro_result)
    return 0


def run_method(method: str, csv_path: Path, options: dict[str, Any]) -> tuple[RunMeta, CalibrationResult]:
    """A method (the static or the scalar) on a run file read whole."""
    run_data = read_run(csv_path)
    _warn(csv_path, check_run(run_data))
    return run_data.meta, METHODS[method].calibrate(run_data, **options)


def print_result(result: CalibrationResult, meta: RunMeta, name: str, requirement: StandRequirements,
                 k: float) -> None:
    """The result's tables (value, budget, verdict, methodical budget); refuses a result with a NaN."""
    bad = first_non_finite(result.to_json())
    if bad is not None:
        raise CliError(f"{name}: the {result.method} method gave {bad}; no result written")
    if isinstance(result.extra.get("dwells"), list):
        print(describe(result.extra["dwells"]))
    nominal = meta.nominal()
    print(result_table(result, nominal))
    print(budget_table(result, nominal.output_unit))
    print(verdict_table(judge(result, nominal, requirement, k), requirement))
    if "budget" in result.extra:
        from triadcal.estimator.budget import MethodicalBudget
        print(MethodicalBudget.from_json(result.extra["budget"]).format())
    if "thermal" in result.extra:
        print(thermal_line(result, nominal.output_unit))


def thermal_line(result: CalibrationResult, output_unit: str) -> str:
    """What the run's temperature was and what became of k_T (the dynamic method's extra["thermal"])."""
    thermal = result.extra["thermal"]
    values, sigmas = result.flat(), result.flat_sigma()
    if values.get("k_T_x") is None:
        slopes = "k_T not shown (the temperature changed too little); the budget takes the measured change"
    else:
        slopes = "k_T " + ", ".join(f"{a} {values[f'k_T_{a}']:+.4g} ± {sigmas[f'k_T_{a}']:.2g}"
                                    for a in "xyz") + f" {output_unit}/degC"
    return (f"temperature: W0 at {thermal['reference_C']:.2f} degC (the warm-up's); it changed "
            f"{thermal['change_C']:+.3g} degC ({thermal['rate_C_per_h']:+.3g} degC/h) over the run; {slopes}")
