"""`triadcal study levelling|duration|zeros --out DIR`: Monte-Carlo sessions of both methods on the
virtual stand (estimator/study.py) written as DIR/<study>.csv and DIR/<study>.png."""
from __future__ import annotations

import argparse
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import DURATION_S, DWELL_S, RATE_HZ, SEED
from triadcal.app.commands.terminal_progress import TerminalProgress
from triadcal.estimator.atomic import check_outputs

if TYPE_CHECKING:
    from triadcal.estimator.study import StudyRow

TITLES = {"levelling": "Error and stated uncertainty vs the stand's levelling error",
          "duration": "Error and stated uncertainty vs the test's duration (stand levelled within 2')",
          "zeros": "Error and stated uncertainty vs the angle sensors' zero offsets (stand levelled within 2')"}


def _numbers(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise CliError(f"expected numbers separated by commas, got {text!r}") from None
    if not values:
        raise CliError("expected at least one number")
    return values


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Run the static and dynamic methods on many simulated sessions and write "
                     "DIR/<study>.csv and DIR/<study>.png: RMS error against the truth and RMS stated "
                     "uncertainty of W0, dK and the angles per method (docs/studies.md).")
    studies = p.add_subparsers(dest="study", metavar="STUDY", required=True)
    lev = studies.add_parser("levelling", help="error vs the stand's levelling error (seed claim 2)")
    lev.add_argument("--levelling-arcmin", default="0,15,30,45,60", metavar="LIST",
                     help="levelling errors about each axis, arcmin (default 0,15,30,45,60)")
    dur = studies.add_parser("duration", help="error vs the test's duration (seed claim 3)")
    dur.add_argument("--oscillation-s", default="30,60,90", metavar="LIST",
                     help="dynamic: oscillation times after 10 s still (default 30,60,90)")
    dur.add_argument("--dwell-s", default="5,20,60,180", metavar="LIST",
                     help="static: dwells per position, 12 positions (default 5,20,60,180: 2 to 37 min)")
    zeros = studies.add_parser("zeros", help="error vs the angle sensors' zero offsets (METHOD.md section 10)")
    zeros.add_argument("--zero-arcmin", default="0,5,10,20", metavar="LIST",
                       help="zero offset of each angle sensor, arcmin, stated as their sigma (default 0,5,10,20)")
    for s in (lev, zeros):   # one run length per method at every point
        s.add_argument("--oscillation-s", type=DURATION_S, default=90.0,
                       help="dynamic: oscillation time (default 90 s)")
        s.add_argument("--dwell-s", type=DWELL_S, default=30.0, help="static: dwell per position, 12 positions "
                                                                     "(default 30 s)")
    for s in (lev, dur, zeros):
        s.add_argument("--out", type=Path, required=True, metavar="DIR")
        s.add_argument("--seeds", type=int, default=20, help="simulated sessions per point (default 20)")
        s.add_argument("--processes", type=int, default=os.cpu_count() or 1,
                       help="worker processes (default: one per CPU)")
        s.add_argument("--rate-hz", type=RATE_HZ, default=1000.0, help="sample rate of both methods (default 1000)")
        s.add_argument("--noise-mg", type=float, default=15.0,
                       help="white noise of each output per sample (default 15 mg; keep the noise density "
                            "15 mg x sqrt(rate / 1000 Hz) to compare runs at other rates)")
        s.add_argument("--seed", type=SEED, default=0, help="base random seed (default 0)")
        s.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # the methods and matplotlib are imported here, not at every start of the command line
    from triadcal.app.report.study_figure import save_study_figure
    from triadcal.estimator.study import (
        StudySettings,
        duration_points,
        levelling_points,
        run_study,
        write_csv,
        zeros_points,
    )

    csv_path, png_path = args.out / f"{args.study}.csv", args.out / f"{args.study}.png"
    check_outputs([("--out", csv_path), ("--out", png_path)], folders=[("--out", args.out)])
    settings = StudySettings(seeds=args.seeds, sample_rate_hz=args.rate_hz, noise_mg=args.noise_mg,
                             base_seed=args.seed)
    if args.study == "levelling":
        points = levelling_points(_numbers(args.levelling_arcmin), args.oscillation_s, args.dwell_s)
    elif args.study == "zeros":
        points = zeros_points(_numbers(args.zero_arcmin), args.oscillation_s, args.dwell_s)
    else:
        points = duration_points(_numbers(args.oscillation_s), _numbers(args.dwell_s))
    start = time.perf_counter()
    with TerminalProgress(f"{args.study} study", "sessions") as progress:
        rows = run_study(points, settings, args.processes, progress)
    write_csv(csv_path, rows)
    save_study_figure(png_path, rows, args.study, TITLES[args.study])
    print(summary(rows))
    print(f"wrote {csv_path} and {png_path}: {len(rows)} points x {settings.seeds} seeds "
          f"in {time.perf_counter() - start:.0f} s")
    return 0


def summary(rows: Sequence[StudyRow]) -> str:
    """One line per point (estimator.study.StudyRow): RMS error / RMS u per group, and the share within U."""
    lines = [f"{'method':8} {'levelling':>9} {'zeros':>6} {'duration':>9}  {'W0 err/u mg':>17} {'dK err/u %':>17} "
             f"{'angles err/u':>17} {'within U':>8}"]
    for r in rows:
        cells = ["-" if g is None else f"{g.rms_error:.3g}/{g.rms_u:.3g}"
                 for g in (r.groups.get(n) for n in ("W0", "dK", "angles"))]
        lines.append(f"{r.point.method:8} {r.point.levelling_arcmin:8g}' {r.point.zero_arcmin:5g}' "
                     f"{r.point.duration_s:8.0f}s  "
                     + " ".join(f"{c:>17}" for c in cells) + f" {r.within_U:8.0%}")
    return "\n".join(lines)
