"""`triadcal record`: run a procedure on any plugin's devices and record it, without the GUI."""
from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import DURATION_S, DWELL_S
from triadcal.estimator.atomic import Named, check_outputs
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan

if TYPE_CHECKING:
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.app.session.runner import ProcedureRunner, RunOutcome
    from triadcal.estimator.multi.fixture import Fixture
    from triadcal.estimator.runfile import RunMeta
    from triadcal.plugins.api import AccelerometerModule, DeviceKindName, Settings
    from triadcal.plugins.registry import DeviceKind

TRAJECTORIES = ("dynamic", "static-6", "static-12", "static-24")


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Run the dynamic law or a static plan on a stand and module of any plugin "
                     "(see `triadcal plugins`), recording to DIR while it runs. Ctrl-C aborts: "
                     "the stand is stopped and the recording kept, marked incomplete.")
    p.add_argument("--stand", default="sim", help="stand device name (default sim)")
    p.add_argument("--module", default="sim", help="module device name (default sim)")
    p.add_argument("--level", help="level device name (e.g. sim, manual); none by default")
    p.add_argument("--trajectory", default="dynamic", choices=TRAJECTORIES,
                   help="the dynamic law (seed eq. 9) or a static plan of 6, 12 or 24 positions (default dynamic)")
    p.add_argument("--dwell-s", type=DWELL_S, default=60.0, help="dwell per static position (default 60)")
    p.add_argument("--move-s", type=DURATION_S, default=6.0,
                   help="time of each move between static positions (default 6)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting for every chosen device that has it (value as JSON, else text), "
                        "e.g. --set preset=static-12; repeatable")
    for kind in ("stand", "module", "level"):
        p.add_argument(f"--{kind}-set", action="append", default=[], metavar="KEY=VALUE",
                       help=f"a setting of the {kind} only")
    p.add_argument("--instant", action="store_true", help="simulated time (simulated and replay devices only)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="the recording's directory (new)")
    p.add_argument("--export", type=Path, metavar="CSV|DIR",
                   help="also write the run file (run format); for a module sampling several triads "
                        "(e.g. --module-set modules=4), the session folder DIR (one run per triad)")
    p.set_defaults(func=run)


def setting_texts(pairs: list[str], option: str) -> dict[str, str]:
    """KEY=VALUE pairs as typed; each device's schema parses the values."""
    texts = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key.strip():
            raise CliError(f"{option} {pair!r}: expected KEY=VALUE")
        texts[key.strip()] = text
    return texts


def parse_device_settings(device_kind: DeviceKind, texts: dict[str, str], option: str) -> Settings:
    """The texts parsed and checked by the device's schema; one line naming the setting and what it takes."""
    from triadcal.plugins.api import SettingsError

    try:
        return device_kind.schema.parse(texts)
    except SettingsError as exc:
        raise CliError(f"{option}: {device_kind.kind} '{device_kind.name}': {exc}") from None


def build_trajectory(name: str, dwell_s: float, move_s: float) -> HarmonicLaw | StaticPlan:
    if name == "dynamic":
        return HarmonicLaw()
    return StaticPlan.standard(int(name.split("-")[1]), dwell_s=dwell_s, move_s=move_s)


def run(args: argparse.Namespace) -> int:
    from triadcal.app.recording.export import aligned, check_export, export_recording, notes
    from triadcal.app.recording.reader import read_recording
    from triadcal.app.recording.recorder import Recorder
    from triadcal.app.session.devices import ConnectedDevices
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.app.session.runner import ProcedureRunner
    from triadcal.plugins.api import DeviceError, device_warnings
    from triadcal.plugins.manager import load_plugins

    plugins = load_plugins()
    common = setting_texts(args.set, "--set")
    chosen: dict[DeviceKindName, str | None] = {"stand": args.stand, "module": args.module, "level": args.level}
    own_texts = {kind: setting_texts(getattr(args, f"{kind}_set"), f"--{kind}-set") for kind in chosen}
    choices: dict[str, DeviceChoice] = {}  # as ConnectedDevices.open takes them
    used: set[str] = set()
    own_settings: dict[DeviceKindName, Settings] = {}
    for kind, name in chosen.items():
        if name is None:
            continue
        try:
            device_kind = plugins.registry.get(kind, name)
        except KeyError as exc:
            raise CliError(exc.args[0]) from None
        shared = {k: v for k, v in common.items() if k in device_kind.schema}
        used |= set(shared)
        own_settings[kind] = parse_device_settings(device_kind, own_texts[kind], f"--{kind}-set")
        choices[kind] = DeviceChoice(name, {**parse_device_settings(device_kind, shared, "--set"),
                                            **own_settings[kind]})
    unused = sorted(set(common) - used)
    if unused:
        raise CliError(f"--set {', '.join(unused)}: no chosen device has such a setting")
    check_outputs([], folders=[("--out", args.out)])
    if args.out.exists() and any(args.out.iterdir()):
        raise CliError(f"{args.out}: exists and is not empty; choose a new directory")

    try:
        devices = ConnectedDevices.open(plugins.registry, choices, instant=args.instant, several_triads=True)
    except (ValueError, DeviceError) as exc:
        raise CliError(f"cannot connect: {exc}") from None
    for line in device_warnings(devices.stand, devices.module, devices.level):
        print(f"warning: {line}", file=sys.stderr, flush=True)
    fixture = devices.module.fixture
    if args.export:  # before the run: a result with nowhere to go is found out now, not after it
        try:
            files, folders = export_outputs(args.export, fixture)
            check_outputs(files, folders=[("--out", args.out), *folders])
            check_export(args.export, args.out, fixture)
        except Exception:
            devices.close()
            raise
    # "profile" in the recording's settings is the trajectory: the key recordings already carry.
    settings = {"devices": chosen, "profile": args.trajectory, "dwell_s": args.dwell_s, "move_s": args.move_s,
                "instant": args.instant,
                "set": common, "device_settings": own_settings}
    recorder = Recorder(args.out, meta=module_meta(devices.module), settings=settings, plugins=plugins.versions(),
                        fixture=fixture)
    trajectory = build_trajectory(args.trajectory, args.dwell_s, args.move_s)
    runner = ProcedureRunner(devices.stand, devices.module, trajectory,
                             clock=devices.context.clock, recorder=recorder, level=devices.level)
    try:
        outcome = _run_until_done_or_interrupted(runner)
    finally:
        devices.close()
    print(f"{outcome.status}: {outcome.message}; {outcome.samples} samples over {outcome.duration_s:.1f} s, "
          f"recorded in {args.out}")
    if runner.stream is not None:
        for stream, counts in runner.stream.totals().stamps.items():
            if note := counts.describe(f"live {stream}"):
                print(f"warning: {note}", file=sys.stderr)
    if args.export and outcome.samples:
        recording = read_recording(args.out)
        exported = aligned(recording)
        print(export_recording(args.export, recording, exported))
        for note in notes(recording, exported):
            print(f"warning: {note}", file=sys.stderr)
    return 0 if outcome.complete else 1


def export_outputs(target: Path, fixture: Fixture | None) -> tuple[list[Named], list[Named]]:
    """The files --export makes (a run, or a session of the module's triads) and its folder, if a session."""
    from triadcal.estimator.multi.session import session_outputs
    from triadcal.estimator.runfile import run_outputs

    if fixture is None:
        return run_outputs(target, "--export"), []
    return session_outputs(target, fixture.serials, "--export"), [("--export", target)]


def module_meta(module: AccelerometerModule) -> RunMeta:
    """The run's unit and, where the module states it, its nominal scale (offset 0)."""
    from triadcal.estimator.runfile import RunMeta

    if module.nominal_per_g is None:
        return RunMeta(output_unit=module.unit)
    return RunMeta(K_nominal_mV_per_g=(module.nominal_per_g,) * 3, W0_nominal_mV=(0.0,) * 3, output_unit=module.unit)


def _run_until_done_or_interrupted(runner: ProcedureRunner) -> RunOutcome:
    """The runner in a worker thread; meanwhile Ctrl-C sets its abort flag instead of raising
    KeyboardInterrupt somewhere in the main thread (say, inside Thread.start)."""
    result: list[RunOutcome] = []
    done = threading.Event()

    def work() -> None:
        try:
            result.append(runner.run())
        finally:
            done.set()

    previous = signal.signal(signal.SIGINT, lambda signum, frame: runner.abort.set())
    try:
        threading.Thread(target=work, name="triadcal-record", daemon=True).start()
        while not done.wait(0.2):
            pass
    finally:
        signal.signal(signal.SIGINT, previous)
    return result[0]
