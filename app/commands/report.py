"""`triadcal report`: the session's PDF report, and optionally its calibration file and history entry."""
from __future__ import annotations

import argparse
from pathlib import Path

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.history import add_db_options
from triadcal.app.commands.verdict_options import add_requirement_options, coverage_k, requirement_from
from triadcal.app.session.formats import RUN, TRACK, expect, load_result, read_as
from triadcal.estimator.atomic import check_outputs
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.methods import METHODS, PREFERENCE
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import run_files


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Build one PDF for the calibration session: settings, results with sigmas "
                     "and pass/fail, the static vs dynamic comparison (seed Table 5), the methodical "
                     "error budget, convergence and residual plots. A result with method 'truth' "
                     "(from triadcal simulate) is shown as the reference.")
    p.add_argument("run", type=Path, metavar="RUN.csv")
    p.add_argument("--results", type=Path, nargs="+", required=True, metavar="RESULT.json")
    p.add_argument("-o", "--out", type=Path, required=True, metavar="REPORT.pdf")
    p.add_argument("--track", "--history", dest="track", type=Path, metavar="TRACK.csv",
                   help="the dynamic filter's estimate track (triadcal calibrate --track) for the convergence "
                        "plots (--history is the old name)")
    s = p.add_argument_group("session")
    s.add_argument("--serial", help="the module's serial number")
    s.add_argument("--operator", default="")
    s.add_argument("--stand", default="")
    add_requirement_options(p, "--coverage")
    c = p.add_argument_group("calibration file")
    c.add_argument("--calibration-file", type=Path, metavar="CAL.json",
                   help="also write the module's calibration file (needs --serial) and store it in the history")
    c.add_argument("--calibrate-with", choices=PREFERENCE,
                   help=f"the result the calibration file holds (default: {', else '.join(PREFERENCE)})")
    add_db_options(c)
    c.add_argument("--no-history", action="store_true", help="do not store the calibration in the history")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate every input and output first, then write: a failure leaves no file behind."""
    from triadcal.app.history.offline import save_calibration
    from triadcal.app.history.target import parse_target
    from triadcal.app.report import build_report

    data = read_as(args.run, RUN)
    results = [load_result(path, "--results") for path in args.results]
    if args.track is not None:
        expect(args.track, TRACK, flag="--track")
    if all(METHODS[r.method].truth for r in results):
        measured = [m.name for m in METHODS.values() if m.calibrator]
        raise CliError(f"--results: every result is the truth; give at least one {', '.join(measured[:-1])} "
                       f"or {measured[-1]} result")
    if args.calibration_file and not args.serial:
        raise CliError("--calibration-file needs --serial: the file is issued to one module")
    requirement, k = requirement_from(args), coverage_k(args)
    chosen = _chosen(results, args.calibrate_with) if args.calibration_file else None
    if args.calibration_file and chosen is None:
        raise CliError(f"--calibrate-with {args.calibrate_with}: no {args.calibrate_with} result among --results")
    # A mistyped --db is said before anything is written; an unreachable server queues later.
    history = None if not args.calibration_file or args.no_history else parse_target(args.db)
    inputs = [*run_files(args.run, "RUN.csv"), *[("--results", path) for path in args.results],
              *([("--track", args.track)] if args.track else []),
              *([("--db", history.path)] if history is not None and history.path is not None else [])]
    check_outputs([("-o", args.out), *([("--calibration-file", args.calibration_file)] if args.calibration_file
                                       else [])], inputs)
    record = CalibrationRecord.now(args.serial or "", args.operator, args.stand, output_unit=data.meta.output_unit,
                                   run_file=args.run.name, temperature_C=data.mean_temp_C)
    session = {"serial": args.serial, "operator": args.operator, "stand": args.stand, "date_utc": record.date_utc,
               "run_file": args.run.name, "coverage_k": k, "track": args.track}
    out = build_report(data, results, args.out, session=session, requirement=requirement)
    print(f"wrote {out}")
    if chosen is not None:  # --calibration-file was given
        cal = CalibrationFile(chosen, record)
        print(f"wrote {cal.save(args.calibration_file)} ({chosen.method} calibration of module {args.serial})")
        if history is not None:
            save_calibration(cal, history, station=args.station, report_file=str(out.resolve()), run_file=args.run)
    return 0


def _chosen(results: list[CalibrationResult], method: str | None) -> CalibrationResult | None:
    for wanted in ([method] if method else PREFERENCE):
        found = next((r for r in results if r.method == wanted), None)
        if found is not None:
            return found
    return None
