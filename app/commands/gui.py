"""`triadcal gui`: the desktop application (plain `triadcal` opens it too)."""
from __future__ import annotations

from triadcal.app.cli import CliError


def register(sub) -> None:
    p = sub.add_parser("gui", help="open the calibration application (default: simulated devices)",
                       description="Open the main window with the calibration wizard on a device profile.")
    p.add_argument("--profile", default="sim",
                   help="a built-in profile name (resources/profiles) or a profile JSON file (default: sim)")
    p.add_argument("--instant", action="store_true",
                   help="simulated devices run as fast as the computer allows instead of in real time")
    p.set_defaults(func=run)


def run(args) -> int:
    from triadcal.app.session.profile import ProfileError, load_profile

    try:
        load_profile(args.profile)  # a bad profile is a one-line error before any window opens
    except ProfileError as exc:
        raise CliError(str(exc)) from None
    from triadcal.app.gui.app import run_gui

    return run_gui(args.profile, instant=True if args.instant else None)
