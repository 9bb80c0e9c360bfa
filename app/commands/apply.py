"""`triadcal apply`: correct a run's raw outputs into specific force with a calibration file."""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from triadcal.app.commands.calibration_note import noted
from triadcal.app.commands.errors import CliError
from triadcal.app.session.formats import CALIBRATION, RUN, read_as
from triadcal.estimator.atomic import atomic_open, check_outputs
from triadcal.estimator.gyro.correct import corrected_rates_dps
from triadcal.estimator.gyro.results import GyroResult
from triadcal.estimator.gyro.runfile import read_gyro_run
from triadcal.estimator.runfile import run_files

OUTPUT_HEADER = "t_s,fx_g,fy_g,fz_g"
GYRO_HEADER = ",wx_dps,wy_dps,wz_dps"


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Read CAL.json (a calibration file) and RUN.csv (the run format with its "
                     "sidecar) and write t_s,fx_g,fy_g,fz_g. The nonlinearity, when the file has "
                     "it, is removed iteratively; --linear uses the firmware form f = C (W - b) only.")
    p.add_argument("calibration", type=Path, metavar="CAL.json")
    p.add_argument("run", type=Path, metavar="RUN.csv")
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT.csv")
    p.add_argument("--linear", action="store_true", help="apply the firmware's linear form only")
    p.add_argument("--gyro", type=Path, metavar="GYRO.json",
                   help="also turn the run's gyro columns into deg/s (wx_dps..wz_dps) with this gyro result "
                        "(gyro-triad-result/1); its g-sensitivity, where it has one, with the corrected f")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    gyro_input = [] if args.gyro is None else [("--gyro", args.gyro)]
    check_outputs([("-o", args.out)], [("CAL.json", args.calibration), *run_files(args.run, "RUN.csv"), *gyro_input])
    cal = noted(read_as(args.calibration, CALIBRATION), args.calibration.name)
    gyro = None if args.gyro is None else GyroResult.load(args.gyro)
    data = read_as(args.run, RUN)
    for name, unit in ((args.calibration.name, cal.record.output_unit),
                       *(() if gyro is None else ((args.gyro.name, gyro.output_unit),))):
        if data.meta.output_unit != unit:
            raise CliError(f"{args.run.name}: outputs are in {data.meta.output_unit}, but {name} "
                           f"was made for outputs in {unit}")
    f = cal.apply(data.outputs, nonlinear=not args.linear)
    columns, header = [data.t, f], OUTPUT_HEADER
    if gyro is not None:
        raw = read_gyro_run(args.run).gyro
        if raw is None:
            raise CliError(f"{args.run.name}: no gyro columns for --gyro {args.gyro.name}; drop --gyro")
        columns, header = [*columns, corrected_rates_dps(gyro.params, raw, f)], header + GYRO_HEADER
    table = np.column_stack(columns)
    with atomic_open(args.out) as out:
        np.savetxt(out, table, fmt=["%.6f"] + ["%.7f"] * (table.shape[1] - 1),
                   delimiter=",", header=header, comments="")
    print(f"wrote {args.out}: {data.samples} samples corrected with the {cal.result.method} calibration "
          f"of module {cal.record.serial} ({cal.record.date_utc})"
          + ("" if gyro is None else f" and the gyro's {gyro.method} result "
             f"({'with' if gyro.params.Gs is not None else 'without'} g-sensitivity)"))
    return 0
