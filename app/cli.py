"""The `triadcal` command line: one sub-command per module in app/commands.

Plain `triadcal` opens the GUI. Errors that name a bad input (a malformed file, an
impossible option) are printed as one line and exit with status 2, never as a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from triadcal import __version__
from triadcal.estimator.atomic import WriteError
from triadcal.estimator.results import ResultFileError
from triadcal.estimator.runfile import RunFileError

# Each module has register(subparsers); its parser sets `func` to the command's runner.
COMMAND_MODULES = [
    "simulate", "import_run", "calibrate", "compare", "plan", "apply", "report", "history",
    "record", "recording", "emulate", "plugins", "ports", "study", "gui",
]


class CliError(Exception):
    """A user error with a message that says what to change."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="triadcal", description=(
        "Calibrate a triad of MEMS accelerometers on a two-axis rotary stand: "
        "static, scalar and dynamic (Kalman) methods."))
    parser.add_argument("--version", action="version", version=f"triadcal {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"triadcal.app.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    if not argv:
        argv = ["gui"]
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (CliError, RunFileError, ResultFileError, WriteError) as exc:
        print(f"triadcal {args.command}: error: {exc}", file=sys.stderr)
        return 2
