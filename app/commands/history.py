"""`triadcal history`: a module's calibrations over time and each parameter's drift; the lab's
shared history (store, latest for flashing, copy into a server, send the offline queue)."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from triadcal.app.commands.calibration_note import noted
from triadcal.app.commands.errors import CliError
from triadcal.app.history import HistoryStore
from triadcal.app.history.drift import (
    PLOT_FORMATS,
    drift_text,
    drifts,
    listing_text,
    parameter_names,
    plot_drift,
    plot_format,
)
from triadcal.app.history.offline import open_history, save_calibration, sync_queue
from triadcal.app.history.shown import shown
from triadcal.app.history.target import parse_target
from triadcal.app.history.transfer import copy_records
from triadcal.app.session.formats import CALIBRATION, read_as
from triadcal.app.userdirs import history_db_path
from triadcal.estimator.atomic import check_outputs
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.methods import METHODS

# Plotted when --param is not given: the parameters every method reports.
DEFAULT_PLOT = ("K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z", "alpha_x", "alpha_y", "beta_x", "beta_z",
                "gamma_y", "gamma_z")


def add_db_options(parser: argparse._ActionsContainer) -> None:
    """--db and --station, for every command that uses the history."""
    parser.add_argument("--db", metavar="PATH|URL",
                        help="history database: a SQLite file or a postgresql://USER@HOST/DATABASE URL "
                             f"(default: $TRIADCAL_DB, else {history_db_path()})")
    parser.add_argument("--station", help="the station stored with each calibration "
                                          "(default: $TRIADCAL_STATION, else this computer's host name)")


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("With SERIAL: the module's calibrations, oldest first, and for every "
                     "parameter its first and last value, change (also in sigmas) and spread. "
                     "Without SERIAL: the modules in the database. --add stores calibration files.")
    p.add_argument("serial", nargs="?", metavar="SERIAL")
    add_db_options(p)
    p.add_argument("--add", type=Path, nargs="+", metavar="CAL.json", help="store calibration files first")
    p.add_argument("--method", choices=[m.name for m in METHODS.values() if m.calibration_rank is not None],
                   help="only calibrations by this method")
    p.add_argument("--param", nargs="+", metavar="NAME", help="parameters to show and plot (e.g. K_x W0_z alpha_x)")
    p.add_argument("--plot", type=Path, metavar="OUT.png", help="also plot the drift of the parameters")
    p.add_argument("--latest", action="store_true",
                   help="print the module's latest calibration file (exit 2 when it has none)")
    p.add_argument("--format", choices=("json", "firmware"), default="json",
                   help="with --latest: the whole calibration file, or only what a firmware needs "
                        "(C, b and the output unit)")
    p.add_argument("--copy-to", metavar="URL", help="copy every calibration of --db into this database "
                                                    "(e.g. a lab's PostgreSQL server) and compare the counts")
    p.add_argument("--sync", action="store_true",
                   help="send the calibrations queued while the server was unreachable")
    p.set_defaults(func=run)


def _require_existing_sqlite(db: str | None) -> None:
    """A --db file that does not exist is a typo unless --add is to store into it: reading never creates one."""
    if db is None:
        return   # the per-user default: made on first use
    target = parse_target(db)
    if target.path is not None and not target.path.exists():
        raise CliError(f"--db {target.path}: no such history database (a new one is made only by --add)")


def run(args: argparse.Namespace) -> int:
    if args.latest and not args.serial:
        raise CliError("--latest needs SERIAL")
    if args.plot is not None:
        db = parse_target(args.db).path
        check_outputs([("--plot", args.plot)], [*[("--add", path) for path in args.add or []],
                                                 *([("--db", db)] if db is not None else [])])
        if plot_format(args.plot) is None:
            raise CliError(f"--plot {args.plot}: not an image file name; use {', '.join(PLOT_FORMATS)}")
    if not args.add:
        _require_existing_sqlite(args.db)
    if args.copy_to:
        return _copy(args)
    if args.sync:
        return _sync(args)
    for path in args.add or []:
        cal = read_as(path, CALIBRATION, "--add")
        save_calibration(cal, args.db, station=args.station, run_file=_run_beside(path, cal))
    if args.add and not args.serial:
        return 0
    with open_history(args.db, station=args.station) as store:
        if args.latest:
            return _latest(store, args)
        if not args.serial:
            serials = store.serials()
            print(f"{store.target}: {len(serials)} module(s)" + "".join(f"\n  {shown(s)}" for s in serials))
            return 0
        calibrations = store.calibrations(args.serial, args.method)
        where = store.target
    if not calibrations:
        raise CliError(f"no calibrations of module {args.serial!r}"
                       + (f" by the {args.method} method" if args.method else "") + f" in {where}")
    known = parameter_names(calibrations)
    unknown = [n for n in args.param or [] if n not in known]
    if unknown:
        raise CliError(f"--param: no values of {shown(', '.join(unknown))} for module {shown(args.serial)}; "
                       f"known: {shown(', '.join(known))}")
    rows = [d for d in drifts(calibrations) if not args.param or d.name in args.param]
    print(listing_text(args.serial, calibrations))
    print()
    print(drift_text(rows))
    if args.plot:
        names = args.param or [n for n in DEFAULT_PLOT if n in known]
        print(f"wrote {plot_drift(args.serial, calibrations, names, args.plot)}")
    return 0


def _run_beside(cal_path: Path, cal: CalibrationFile) -> Path | None:
    """The run the calibration was made from, when it lies beside the file (its hash is stored)."""
    run = cal_path.parent / cal.record.run_file if cal.record.run_file else None
    return run if run is not None and run.is_file() else None


def _latest(store: HistoryStore, args: argparse.Namespace) -> int:
    latest = store.latest(args.serial)
    if latest is None:
        raise CliError(f"no calibrations of module {args.serial!r} in {store.target}")
    document = noted(store.document(latest.id), f"{store.target}: calibration {latest.id}").to_json()
    if args.format == "firmware":
        block = document["calibration"]
        document = {"serial": latest.serial, "date_utc": latest.date_utc, "method": latest.method,
                    "station": latest.station, "content_sha256": latest.content_sha256,
                    "output_unit": block["output_unit"], **block["firmware"]}
    print(json.dumps(document, indent=2))
    return 0


def _copy(args: argparse.Namespace) -> int:
    with HistoryStore(args.db) as source, HistoryStore(args.copy_to, station=args.station) as target:
        copied = copy_records(source, target)
    print(f"copied {copied.added} calibration(s) from {source.target} to {target.target} "
          f"({copied.present} already there); source {copied.source}, found in the target {copied.found}")
    if copied.found != copied.source:
        raise CliError(f"{target.target}: holds {copied.found} of the source's {copied.source} calibrations")
    return 0


def _sync(args: argparse.Namespace) -> int:
    with HistoryStore(args.db) as store:
        if not store.target.is_server:
            raise CliError(f"--sync: {store.target} is not a server; the offline queue is for a PostgreSQL history")
        print(f"sent {sync_queue(store)} calibration(s) from the offline queue to {store.target}")
    return 0
