"""`triadcal calibrate DIR`: a session folder, every module's result and, dynamic, the stand's.

The dynamic method runs each module's filter in its own process and fuses the stand's
errors from all of them (estimator/multi); static and scalar run per module.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from triadcal.app.commands.calibrate import levelling_input, print_result, run_method, with_method_options
from triadcal.app.commands.errors import CliError
from triadcal.app.commands.terminal_progress import TerminalProgress
from triadcal.estimator.atomic import check_outputs
from triadcal.estimator.dwell import CalibrationInputError
from triadcal.estimator.multi.fixture import serial_file_stem
from triadcal.estimator.multi.session import Session, read_session

if TYPE_CHECKING:
    from triadcal.estimator.methods import Method
    from triadcal.estimator.multi.stand_result import StandResult
    from triadcal.estimator.requirements import StandRequirements
    from triadcal.estimator.results import CalibrationResult

STAND_FILE = "stand.json"


def run_session(args: argparse.Namespace, method: Method, options: dict[str, Any], requirement: StandRequirements,
                k: float) -> int:
    if args.track is not None:
        raise CliError("--track applies to one run; a session's modules have one track each (not written)")
    session = read_session(args.run_csv)
    outputs = _check_outputs(args, session)
    options = with_method_options(args, method, options)
    with TerminalProgress(f"{args.method} method on {len(session.modules)} modules", "modules",
                          len(session.modules)) as progress:
        if args.method == "dynamic":
            results, stand = _dynamic(session, options, progress)
        else:
            results, stand = {}, None
            for module in session.modules:
                results[module.serial] = _per_module(args.method, module.csv_path, options)
                progress(len(results))
    for module in session.modules:
        print(f"== module {module.serial}")
        print_result(results[module.serial], module.meta, module.csv_path.name, requirement, k)
    if stand is not None:
        print(stand.table())
    if outputs is None:
        return 0
    for serial, result in results.items():
        result.save(outputs / f"{serial_file_stem(serial)}.json")
    if stand is not None:
        stand.save(outputs / STAND_FILE)
    print(f"wrote {len(results)} results{' and ' + STAND_FILE if stand else ''} in {outputs}")
    return 0


def _check_outputs(args: argparse.Namespace, session: Session) -> Path | None:
    """OUTDIR/<serial>.json (and stand.json), checked before any work; never onto an input."""
    folder: Path | None = args.output
    if folder is None:
        return None
    names = [f"{serial_file_stem(s)}.json" for s in session.serials]
    names += [STAND_FILE] if args.method == "dynamic" else []
    check_outputs([("-o", folder / name) for name in names],
                  [("RUN.csv", path) for path in session.inputs] + levelling_input(args), folders=[("-o", folder)])
    return folder


def _per_module(method: str, csv_path: Path, options: dict[str, Any]) -> CalibrationResult:
    try:
        return run_method(method, csv_path, options)[1]
    except CalibrationInputError as exc:
        raise CliError(f"{csv_path.name}: {exc}") from None


def _dynamic(session: Session, options: dict[str, Any],
             bar: TerminalProgress) -> tuple[dict[str, CalibrationResult], StandResult]:
    from triadcal.app.commands.run import ConsoleListener
    from triadcal.app.session.multi_module import calibrate_session_folder

    # A line on stderr as each module's filter ends, and the bar on a terminal; Ctrl-C stops the run,
    # and its workers, instead of an abort flag.
    try:
        joint = calibrate_session_folder(session, nonlinearity=options.get("nonlinearity", False),
                                         angle_offset_ms=options.get("angle_offset_ms") or 0.0,
                                         listener=ConsoleListener(bar)).result
    except CalibrationInputError as exc:   # names the module
        raise CliError(f"{session.folder.name}: {exc}") from None
    for serial, warnings in joint.warnings.items():
        for warning in warnings:
            print(f"warning: {serial}: {warning}", file=sys.stderr)
    return joint.modules, joint.stand
