"""`triadcal run`: a whole lab session without a window, on the engine the window runs (app.session.engine).

The wizard's steps in order (connect and check the streams, home, the extra step's level reading,
plan, run the procedures, calibrate, save) print a line each and a progress bar on a terminal; the
files are what the wizard's Save writes, and the verdict table ends it. Ctrl-C aborts safely: the
job stops at its next check, the stand is stopped and the recording kept, marked incomplete.
"""
from __future__ import annotations

import argparse
import math
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import DURATION_S, DWELL_S
from triadcal.app.commands.terminal_progress import TerminalProgress
from triadcal.app.session.job_listener import ControlledListener
from triadcal.estimator.atomic import check_outputs

if TYPE_CHECKING:

    from triadcal.app.session.engine import Engine
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.app.session.settings import SessionResults, SessionSettings
    from triadcal.estimator.trajectory import HarmonicLaw

T = TypeVar("T")

PROCEDURES = ("static", "dynamic")
STREAM_CHECK_S = 2.0


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Run a whole calibration session without a window, as the wizard does: connect and check, "
                     "home, the extra step's level reading, the procedures, calibrate and save. Ctrl-C aborts: the "
                     "stand is stopped and the recording kept, marked incomplete.")
    p.add_argument("--profile", default="sim", help="device profile: a name or a JSON file (default sim)")
    p.add_argument("--serial", required=True, help="the module's serial number")
    p.add_argument("--operator", default="", help="who calibrates (for the calibration file and the history)")
    p.add_argument("--procedures", default="static,dynamic",
                   help="static, dynamic or both, comma-separated (default both)")
    p.add_argument("--order", choices=("static-first", "dynamic-first"), default="static-first")
    p.add_argument("--positions", type=int, default=12, choices=(6, 12, 24), help="static positions (default 12)")
    p.add_argument("--dwell-s", type=DWELL_S, default=60.0, help="dwell per static position (default 60)")
    p.add_argument("--oscillation-s", type=DURATION_S,
                   help="the dynamic run's oscillation; default: what meets the requirement, as the wizard proposes")
    level = p.add_mutually_exclusive_group()
    level.add_argument("--level-reading", type=float, metavar="ARCMIN",
                       help="the extra step's reading dpsi - dlambda2, arcmin (default: the profile's level device)")
    level.add_argument("--no-level-reading", action="store_true",
                       help="skip the extra step (dlambda2, gamma_y, gamma_z are then not separable)")
    p.add_argument("--level-sigma", type=float, default=0.5, help="the reading's 1-sigma, arcmin (default 0.5)")
    p.add_argument("--levelled-within", type=float, metavar="ARCMIN",
                   help="the levelling you confirm the stand has (the static budget takes it)")
    p.add_argument("--fixture", type=Path, help="several modules on the platter (a simulated module only)")
    p.add_argument("--out", type=Path, required=True, help="folder for what the wizard's Save writes")
    p.add_argument("--no-history", action="store_true", help="do not store the calibration in the history")
    p.add_argument("--instant", action="store_true", help="simulated devices as fast as they compute")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from triadcal.app.session.engine import Engine, EngineSpec
    from triadcal.app.session.job_listener import JobAborted
    from triadcal.app.session.profile import load_profile
    from triadcal.app.session.save import module_stem
    from triadcal.app.session.settings import SessionSettings
    from triadcal.app.userdirs import history_db_path, recordings_dir
    from triadcal.plugins.manager import load_plugins

    module_stem(args.serial)   # a serial that cannot name the saved files is said now, not after the session
    check_outputs([], [(flag, Path(path)) for flag, path in (("--profile", args.profile), ("--fixture", args.fixture))
                       if path is not None and Path(path).is_file()], folders=[("--out", args.out)])
    procedures = tuple(p.strip() for p in args.procedures.split(",") if p.strip())
    unknown = [p for p in procedures if p not in PROCEDURES]
    if unknown or not procedures:
        raise CliError(f"--procedures: {', '.join(unknown) or 'none given'}; choose from {', '.join(PROCEDURES)}")
    profile = load_profile(args.profile)
    settings = SessionSettings.from_profile(profile)
    settings.operator, settings.serial = args.operator, args.serial
    settings.static_first = args.order == "static-first"
    settings.levelled_within_arcmin = args.levelled_within
    settings.fixture_path = args.fixture
    engine = Engine(EngineSpec.of(load_plugins(), recordings_dir(), history_db_path()))
    listener = ConsoleListener()
    with aborting_on_ctrl_c(listener):
        try:
            written, session = session_steps(engine, listener, settings, procedures, args, profile.devices,
                                             args.instant or profile.instant)
        except JobAborted:
            print(f"triadcal run: aborted: the stand was stopped; the recording so far is kept under "
                  f"{recordings_dir()}", file=sys.stderr)
            return 130
        finally:
            engine.close()
    listener.say(f"saved {len(written)} files in {args.out}")
    print_verdicts(session, settings)
    return 0


def session_steps(engine: Engine, listener: ConsoleListener, settings: SessionSettings, procedures: tuple[str, ...],
                  args: argparse.Namespace, devices: dict[str, DeviceChoice],
                  instant: bool) -> tuple[list[Path], SessionResults]:
    """The wizard's steps in order on the profile's `devices`; returns the files written and the results."""
    from triadcal.estimator.model import LevelCheck
    from triadcal.estimator.trajectory import StaticPlan

    connected = step(listener, "connect", lambda: engine.connect(listener, devices, instant))
    check = step(listener, "stream check", lambda: engine.check_streams(listener, STREAM_CHECK_S,
                                                                       settings.K_nominal))
    problems = check.problems(connected.sample_rate_hz)
    if problems:
        raise CliError("stream check: " + "; ".join(problems))
    step(listener, "home", lambda: engine.move(listener, 0.0, 0.0))
    if not args.no_level_reading:
        step(listener, "turn to lambda1 = 90 deg", lambda: engine.move(listener, math.pi / 2, 0.0))
        settings.level_check = (LevelCheck(args.level_reading, args.level_sigma)
                                if args.level_reading is not None
                                else step(listener, "level reading", lambda: engine.read_level(listener)))
        reading = settings.level_check
        listener.say(f"level reading: dpsi - dlambda2 = {reading.delta_psi_minus_delta_lambda2_arcmin:.2f}"
                     f" ± {reading.sigma_arcmin:.2f} arcmin")
    if "static" in procedures:
        settings.static_plan = StaticPlan.standard(args.positions, dwell_s=args.dwell_s)
    if "dynamic" in procedures:
        settings.dynamic_law = dynamic_law(engine, listener, settings, args.oscillation_s, check.noise_mg)
    calibrate = engine.calibrate_fixture if args.fixture is not None else engine.calibrate
    session = step(listener, "calibration", lambda: calibrate(listener, settings))
    chosen = "dynamic" if "dynamic" in session.results else "static"
    what = {"calibration": True, "report": True, "recording": True, "history": not args.no_history}
    written = step(listener, "save", lambda: engine.save(listener, args.out, settings, chosen, what,
                                                          connected.describe()))
    return written, session


def dynamic_law(engine: Engine, listener: ConsoleListener, settings: SessionSettings, oscillation_s: float | None,
                noise_mg: tuple[float, ...]) -> HarmonicLaw:
    """The seed's law: with the oscillation given, or the one that meets the requirement (the wizard's proposal)."""
    from triadcal.app.session.planning import MAX_OSCILLATION_S
    from triadcal.estimator.trajectory import HarmonicLaw

    if oscillation_s is not None:
        return HarmonicLaw(oscillation_s=oscillation_s)
    noise = sum(noise_mg) / len(noise_mg)
    needed, law = step(listener, "plan", lambda: engine.plan_proposal(listener, settings, HarmonicLaw(), noise))
    if needed is None:
        listener.say(f"plan: no oscillation up to {MAX_OSCILLATION_S:.0f} s meets the requirement at this noise; "
                     "the seed's 90 s")
        return law
    listener.say(f"plan: the requirement is met after {needed:.0f} s of oscillation; planned {law.oscillation_s:.0f} s")
    return law


def step(listener: ConsoleListener, name: str, action: Callable[[], T]) -> T:
    """One step of the session, said as it starts, with its own progress bar."""
    with TerminalProgress(name, "s") as bar:
        listener.bar = bar
        listener.say(f"{name}...")
        try:
            return action()
        finally:
            listener.bar = None


@contextmanager
def aborting_on_ctrl_c(listener: ControlledListener) -> Iterator[None]:
    """Ctrl-C aborts the job (its next check stops the stand) instead of raising wherever the main thread is."""
    previous = signal.signal(signal.SIGINT, lambda signum, frame: listener.abort())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def print_verdicts(session: SessionResults, settings: SessionSettings) -> None:
    from triadcal.app.session.comparison import judge
    from triadcal.app.session.multi_module import module_verdicts
    from triadcal.app.session.verdict_reasons import reasons, summary
    from triadcal.estimator.verdict import overall

    requirement, k = settings.requirement(), settings.coverage_k
    if session.modules is not None:
        for serial, verdicts in module_verdicts(session.modules, requirement, k).items():
            print(f"{serial}: {overall(verdicts)}")
        return
    context = settings.reason_context(session.results)
    for method, result in session.results.items():
        verdicts = judge(result, settings.nominal, requirement, k)
        print(f"{method}: {overall(verdicts)}")
        for line in summary(reasons(method, verdicts, result, context)):
            print(f"  - {line}")


class ConsoleListener(ControlledListener):
    """The engine's JobListener on a terminal: a line per message and phase, the progress on `bar`
    (a step's, see step(), or a command's own)."""

    def __init__(self, bar: TerminalProgress | None = None) -> None:
        super().__init__()
        self.bar = bar

    def say(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text)
        else:
            print(text, file=sys.stderr, flush=True)

    def on_progress(self, elapsed_s: float, total_s: float, unit: str = "s") -> None:
        if self.bar is not None:
            self.bar(elapsed_s, total_s)

    def on_message(self, text: str) -> None:
        self.say(text)

    def on_phase(self, name: str) -> None:
        self.say(name)
