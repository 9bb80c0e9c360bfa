"""`triadcal gui`: the desktop application (plain `triadcal` opens it too)."""
from __future__ import annotations

import argparse
from pathlib import Path


def register(p: argparse.ArgumentParser) -> None:
    p.description = "Open the main window with the calibration wizard on a device profile."
    p.add_argument("--profile", default=None,
                   help="a built-in profile name (resources/profiles) or a profile JSON file "
                        "(default: the one used last, at first sim)")
    p.add_argument("--instant", action="store_true",
                   help="simulated devices run as fast as the computer allows instead of in real time")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from triadcal.app.gui.window_settings import WindowSettings
    from triadcal.app.session.profile import ProfileError, load_profile

    memory = WindowSettings()
    name = args.profile or memory.value("profile", "sim")
    try:
        load_profile(name)  # a bad profile is a one-line error before any window opens
    except ProfileError:
        if args.profile:
            raise
        name = "sim"  # the remembered profile is gone or broken: start on the simulated devices
    memory.set_value("profile", str(Path(name).resolve()) if Path(name).is_file() else name)
    memory.sync()
    from triadcal.app.gui.app import run_gui

    return run_gui(name, instant=True if args.instant else None)
