"""The `triadcal` command line: one sub-command per module in app/commands.

Plain `triadcal` opens the GUI. Only the chosen command's module is imported: the others are
listed by their name and help line alone, so `triadcal --version` and `--help` do not first
import what every command needs (scipy, SQLAlchemy, matplotlib). An InputError (a malformed file,
an impossible option: estimator/errors.py) is printed as one line and exits with status 2, never
as a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Collection
from typing import NamedTuple, NoReturn

from triadcal import __version__
from triadcal.estimator.errors import InputError


class Command(NamedTuple):
    module: str  # in app/commands: register(parser) adds the options and sets `func` to the runner
    help: str  # the line `triadcal --help` lists the command with


COMMANDS = {
    "simulate": Command("simulate", "write a simulated run (run.csv, run.json) and its truth (truth.json)"),
    "import": Command("import_run", "turn another tool's text recording into a run file"),
    "calibrate": Command("calibrate", "estimate the triad's errors from a run file"),
    "compare": Command("compare", "compare result files side by side (and against the truth)"),
    "plan": Command("plan", "Cramér–Rao bound of a planned test; the shortest test for a required accuracy"),
    "apply": Command("apply", "correct a run's outputs into specific force (g) with a calibration file"),
    "report": Command("report", "build the session's PDF report from a run and its results"),
    "history": Command("history", "list a module's calibrations and each parameter's drift"),
    "record": Command("record", "run a procedure on the chosen devices and record it"),
    "recording": Command("recording", "show a run recording (also one cut short) and export it as a run file"),
    "emulate": Command("emulate", "serve emulated devices (stand-serial, stand-can, stand-canopen, module-serial, "
                                  "module-mavlink, level-canopen)"),
    "plugins": Command("plugins", "list the device plugins and whether they loaded"),
    "ports": Command("ports", "list the serial ports a device profile can name"),
    "study": Command("study", "Monte-Carlo studies of both methods: levelling invariance, time to accuracy"),
    "run": Command("run", "a whole calibration session without a window: connect, check, level, run, calibrate, "
                          "save"),
    "gui": Command("gui", "open the calibration application (default: simulated devices)"),
}


class OneLineParser(argparse.ArgumentParser):
    """Refuses a bad command line in one line, as every other bad input is refused, without the usage
    block above it (`--help` shows that). Sub-command parsers are made of the same class."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(commands: Collection[str] = COMMANDS) -> argparse.ArgumentParser:
    """The command line with the options of `commands`, by default every command's (for whatever
    walks each sub-command's help); the others have their name and help line only."""
    parser = OneLineParser(prog="triadcal", description=(
        "Calibrate a triad of MEMS accelerometers on a two-axis rotary stand: "
        "static, scalar and dynamic (Kalman) methods."))
    parser.add_argument("--version", action="version", version=f"triadcal {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, command in COMMANDS.items():
        command_parser = sub.add_parser(name, help=command.help)
        if name in commands:
            importlib.import_module(f"triadcal.app.commands.{command.module}").register(command_parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        argv = ["gui"]
    # The top level takes no option with a value, so its first word that is no option names the command.
    chosen = next((word for word in argv if not word.startswith("-")), None)
    try:
        parser = build_parser(COMMANDS.keys() & {chosen})
    except InputError as exc:  # a default that cannot be worked out, as a $TRIADCAL_HOME on a file
        print(f"triadcal {chosen}: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except InputError as exc:  # every error of a file, a setting or an option, by its own message
        print(f"triadcal {args.command}: error: {exc}", file=sys.stderr)
        return 2
