"""`triadcal compare`: results side by side, their differences and, given the truth, errors in sigmas;
then each one's verdict by the one rule (estimator/verdict.py)."""
from __future__ import annotations

import argparse
from pathlib import Path

from triadcal.app.commands.verdict_options import add_requirement_options, coverage_k, requirement_from
from triadcal.app.session.formats import load_result
from triadcal.estimator.methods import METHODS
from triadcal.estimator.nominal import DEFAULT_NOMINAL
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.tables import comparison_table, verdict_comparison_table
from triadcal.estimator.triad_frame import to_scalar_convention
from triadcal.estimator.verdict import judge


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Print the results side by side with each one's difference from the first; "
                     "with --truth also the truth and each error in sigmas. A scalar result is "
                     "compared with the truth rotated into the scalar method's frame convention. "
                     "Then each result's verdict: U = k u against the requirement.")
    p.add_argument("results", type=Path, nargs="+", metavar="RESULT.json")
    p.add_argument("--truth", type=Path, metavar="truth.json", help="the true values (e.g. from triadcal simulate)")
    add_requirement_options(p)
    p.set_defaults(func=run)


def _labels(paths: list[Path]) -> list[str]:
    labels = [p.stem for p in paths]
    if len(set(labels)) < len(labels):
        labels = [f"{p.parent.name}/{p.stem}" for p in paths]
    if len(set(labels)) < len(labels):
        labels = [f"{label}#{k + 1}" for k, label in enumerate(labels)]
    return labels


def run(args: argparse.Namespace) -> int:
    requirement, k = requirement_from(args), coverage_k(args)
    results = [load_result(p) for p in args.results]
    truth = load_result(args.truth, "--truth") if args.truth else None
    per_column = None
    own_frame = [not METHODS[r.method].sees_orientation for r in results]   # the scalar method's
    if truth is not None:
        per_column = [to_scalar_convention(truth.values) if own else None for own in own_frame]
    labels = _labels(args.results)
    print(comparison_table(list(zip(labels, results)), truth, per_column))
    if truth is not None and any(own_frame):
        print("note: scalar errors are against the truth in the scalar frame (x axis fixed, y in the x-y plane); "
              "the truth column shows the truth as given")
    verdicts = []
    for label, result, seen in zip(labels, results, per_column or [None] * len(results)):
        nominal = result.nominal()
        if nominal is None:
            print(f"note: {label} names no nominal values; its deviations are against the datasheet defaults")
        column_truth = truth if truth is None or seen is None else CalibrationResult(
            "truth", seen, None, truth.duration_s, truth.samples)
        verdicts.append((label, judge(result, nominal or DEFAULT_NOMINAL, requirement, k, column_truth)))
    print(verdict_comparison_table(verdicts, requirement))
    return 0
