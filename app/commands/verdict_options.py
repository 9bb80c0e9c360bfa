"""The options of every command that judges or plans: one coverage factor (--coverage-k)
and the requirement from the accuracy class (seed eqs. 6-8)."""
from __future__ import annotations

import argparse
import math

from triadcal.app.commands.errors import CliError
from triadcal.estimator.requirements import StandRequirements, stand_requirements
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K


def add_coverage_option(group: argparse._ActionsContainer, *old_names: str) -> None:
    group.add_argument("--coverage-k", *old_names, dest="coverage_k", type=float, default=DEFAULT_COVERAGE_K,
                       metavar="K", help=f"coverage factor: a value passes when U = K x u is within the requirement, "
                                         f"u its combined standard uncertainty (default {DEFAULT_COVERAGE_K:g}, "
                                         "about 95 %%)")


def coverage_k(args: argparse.Namespace) -> float:
    if not (math.isfinite(args.coverage_k) and args.coverage_k > 0):
        raise CliError(f"--coverage-k must be a positive number, got {args.coverage_k:g}")
    return args.coverage_k


def add_requirement_options(parser: argparse.ArgumentParser, *old_coverage_names: str) -> None:
    r = parser.add_argument_group("requirement (seed eqs. 6-8)")
    r.add_argument("--class-mg", type=float, default=10.0, help="accuracy class of the triad (default 10 mg)")
    r.add_argument("--range-g", type=float, default=2.0, help="measuring range +-n g (default 2)")
    r.add_argument("--peak-rate", type=float, default=75.0,
                   help="the stand's peak rate, deg/s, which dR's requirement depends on (eq. 8; default 75)")
    add_coverage_option(r, *old_coverage_names)


def requirement_from(args: argparse.Namespace) -> StandRequirements:
    try:
        return stand_requirements(args.class_mg, args.range_g, args.peak_rate)
    except ValueError as exc:
        raise CliError(f"requirement: {exc}") from None
