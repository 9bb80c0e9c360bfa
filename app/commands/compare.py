"""`triadcal compare`: results side by side, their differences and, given the truth, errors in sigmas."""
from __future__ import annotations

from pathlib import Path

from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.tables import comparison_table
from triadcal.estimator.triad_frame import to_scalar_convention


def register(sub) -> None:
    p = sub.add_parser("compare", help="compare result files side by side (and against the truth)",
                       description="Print the results side by side with each one's difference from the first; "
                                   "with --truth also the truth and each error in sigmas. A scalar result is "
                                   "compared with the truth rotated into the scalar method's frame convention.")
    p.add_argument("results", type=Path, nargs="+", metavar="RESULT.json")
    p.add_argument("--truth", type=Path, metavar="truth.json", help="the true values (e.g. from triadcal simulate)")
    p.set_defaults(func=run)


def _labels(paths: list[Path]) -> list[str]:
    labels = [p.stem for p in paths]
    if len(set(labels)) < len(labels):
        labels = [f"{p.parent.name}/{p.stem}" for p in paths]
    if len(set(labels)) < len(labels):
        labels = [f"{label}#{k + 1}" for k, label in enumerate(labels)]
    return labels


def run(args) -> int:
    results = [CalibrationResult.load(p) for p in args.results]
    truth = CalibrationResult.load(args.truth) if args.truth else None
    per_column = None
    if truth is not None:
        per_column = [to_scalar_convention(truth.values) if r.method == "scalar" else None for r in results]
    columns = list(zip(_labels(args.results), results))
    print(comparison_table(columns, truth, per_column))
    if truth is not None and any(r.method == "scalar" for r in results):
        print("note: scalar errors are against the truth in the scalar frame (x axis fixed, y in the x-y plane); "
              "the truth column shows the truth as given")
    return 0
