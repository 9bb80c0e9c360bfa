"""`triadcal apply`: correct a run's raw outputs into specific force with a calibration file."""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from triadcal.app.commands.calibration_note import noted
from triadcal.app.commands.errors import CliError
from triadcal.app.session.formats import CALIBRATION, RUN, read_as
from triadcal.estimator.atomic import atomic_open, check_outputs
from triadcal.estimator.runfile import run_files

OUTPUT_HEADER = "t_s,fx_g,fy_g,fz_g"


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Read CAL.json (a calibration file) and RUN.csv (the run format with its "
                     "sidecar) and write t_s,fx_g,fy_g,fz_g. The nonlinearity, when the file has "
                     "it, is removed iteratively; --linear uses the firmware form f = C (W - b) only.")
    p.add_argument("calibration", type=Path, metavar="CAL.json")
    p.add_argument("run", type=Path, metavar="RUN.csv")
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT.csv")
    p.add_argument("--linear", action="store_true", help="apply the firmware's linear form only")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs([("-o", args.out)], [("CAL.json", args.calibration), *run_files(args.run, "RUN.csv")])
    cal = noted(read_as(args.calibration, CALIBRATION), args.calibration.name)
    data = read_as(args.run, RUN)
    if data.meta.output_unit != cal.record.output_unit:
        raise CliError(f"{args.run.name}: outputs are in {data.meta.output_unit}, but {args.calibration.name} "
                       f"was made for outputs in {cal.record.output_unit}")
    f = cal.apply(data.outputs, nonlinear=not args.linear)
    with atomic_open(args.out) as out:
        np.savetxt(out, np.column_stack([data.t, f]), fmt=["%.6f", "%.7f", "%.7f", "%.7f"],
                   delimiter=",", header=OUTPUT_HEADER, comments="")
    print(f"wrote {args.out}: {data.samples} samples corrected with the {cal.result.method} calibration "
          f"of module {cal.record.serial} ({cal.record.date_utc})")
    return 0
