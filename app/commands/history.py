"""`triadcal history`: a module's calibrations over time and each parameter's drift."""
from __future__ import annotations

from pathlib import Path

from triadcal.app.cli import CliError
from triadcal.app.history import HistoryError, HistoryStore
from triadcal.app.history.drift import drift_text, drifts, listing_text, parameter_names, plot_drift
from triadcal.app.userdirs import history_db_path
from triadcal.estimator.calfile import CalibrationFile

# Plotted when --param is not given: the parameters every method reports.
DEFAULT_PLOT = ("K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z", "alpha_x", "alpha_y", "beta_x", "beta_z",
                "gamma_y", "gamma_z")


def add_db_option(parser) -> None:
    parser.add_argument("--db", type=Path, help="history database (default: $TRIADCAL_HOME/history.sqlite, "
                                                f"else {history_db_path()})")


def register(sub) -> None:
    p = sub.add_parser("history", help="list a module's calibrations and each parameter's drift",
                       description="With SERIAL: the module's calibrations, oldest first, and for every "
                                   "parameter its first and last value, change (also in sigmas) and spread. "
                                   "Without SERIAL: the modules in the database. --add stores calibration files.")
    p.add_argument("serial", nargs="?", metavar="SERIAL")
    add_db_option(p)
    p.add_argument("--add", type=Path, nargs="+", metavar="CAL.json", help="store calibration files first")
    p.add_argument("--method", choices=("static", "scalar", "dynamic"), help="only calibrations by this method")
    p.add_argument("--param", nargs="+", metavar="NAME", help="parameters to show and plot (e.g. K_x W0_z alpha_x)")
    p.add_argument("--plot", type=Path, metavar="OUT.png", help="also plot the drift of the parameters")
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        with HistoryStore(args.db or history_db_path()) as store:
            for path in args.add or []:
                cal = CalibrationFile.load(path)
                print(f"stored {path.name} as calibration {store.add(cal)} of module {cal.record.serial}")
            if not args.serial:
                if not args.add:
                    serials = store.serials()
                    print(f"{store.path}: {len(serials)} module(s)" + "".join(f"\n  {s}" for s in serials))
                return 0
            calibrations = store.calibrations(args.serial, args.method)
    except HistoryError as exc:
        raise CliError(str(exc)) from None
    if not calibrations:
        raise CliError(f"no calibrations of module {args.serial!r}"
                       + (f" by the {args.method} method" if args.method else "")
                       + f" in {args.db or history_db_path()}")
    known = parameter_names(calibrations)
    unknown = [n for n in args.param or [] if n not in known]
    if unknown:
        raise CliError(f"--param: no values of {', '.join(unknown)} for module {args.serial}; "
                       f"known: {', '.join(known)}")
    rows = [d for d in drifts(calibrations) if not args.param or d.name in args.param]
    print(listing_text(args.serial, calibrations))
    print()
    print(drift_text(rows))
    if args.plot:
        names = args.param or [n for n in DEFAULT_PLOT if n in known]
        print(f"wrote {plot_drift(args.serial, calibrations, names, args.plot)}")
    return 0
