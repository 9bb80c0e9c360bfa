"""`triadcal emulate`: serve the wire-protocol emulators, so the real drivers can be tried
without hardware. Several devices named together share one emulated rig (the module sees
the motion the stand executes) and one simulated clock.

    triadcal emulate stand-serial module-serial --link tcp --time-scale 10
    stand-serial socket://127.0.0.1:40321
    module-serial socket://127.0.0.1:40322
    clock stand-serial +80 ppm from 1975.082291 s, link 5 ms + 2 ms jitter
    clock module-serial -40 ppm from 2633.514077 s, link 5 ms + 2 ms jitter
    ready

    triadcal emulate stand-canopen level-canopen module-mavlink --link udp --mavlink-to 14560
    stand-canopen nodes 0x21, 0x22
    level-canopen node 0x30
    module-mavlink udpin:127.0.0.1:14560
    ready

One line per device gives the URL (or pty path) its driver opens, one per device with a
clock of its own gives that clock (its error, its reading at the rig's time 0) and its
link, then `ready`; it serves until interrupted (Ctrl-C, SIGTERM) or for --serve-s seconds.

The serial and CAN stands and the serial module get a realistic link by default: each
samples and stamps on its own clock (--stand-clock-ppm, --module-clock-ppm, from a start
reading of its own), and its stream arrives --latency-ms plus --jitter-ms late; all four
at 0 put every device on the rig's one clock over an exact link.
"""
from __future__ import annotations

import argparse
import signal
import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import RATE_HZ
from triadcal.estimator.model import DEG
from triadcal.estimator.simulate import PRESETS, preset, with_overrides
from triadcal.plugins.api import StandLimits
from triadcal.plugins.emulation.rig import DEFAULT_LIMITS, SimClock
from triadcal.plugins.emulation.serve import DEVICES, STANDS, TIMED, serve
from triadcal.plugins.emulation.timing import IDEAL, LinkTiming

if TYPE_CHECKING:
    import can


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Serve wire-protocol emulators backed by the simulator, on a pty or a TCP "
                     "socket on 127.0.0.1 (serial) or a python-can bus (CAN).")
    p.add_argument("devices", nargs="+", choices=DEVICES, metavar="DEVICE",
                   help=f"one or more of {', '.join(DEVICES)}; together they share one rig")
    p.add_argument("--link", choices=("pty", "tcp", "serial", "udp"), default="pty",
                   help="serial link: a new pty, a TCP socket, or existing serial ports (--serial-port); UDP for "
                        "module-mavlink alone; default pty")
    p.add_argument("--mavlink-to", type=int, metavar="PORT",
                   help="with --link udp: module-mavlink sends to 127.0.0.1:PORT, where its driver listens "
                        "(url=udpin:127.0.0.1:PORT); default: it waits on a port of its own (url=udpout:...)")
    p.add_argument("--serial-port", metavar="URL", nargs="+", action="extend", default=[],
                   help="with --link serial: the emulator's port for each serial device in order (a device path, "
                        "e.g. one end of a socat pty pair, or a null-modem cable to the host)")
    p.add_argument("--port", type=int, default=0, help="first TCP port (default 0: chosen by the OS)")
    p.add_argument("--pty-link", metavar="PATH", nargs="+", action="extend", default=[],
                   help="a symlink to create for each pty, in device order (e.g. --pty-link /tmp/ttyStand "
                        "/tmp/ttyModule)")
    p.add_argument("--preset", default="table4-exp1", choices=sorted(PRESETS), help="the rig's truth")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--time-scale", type=float, default=1.0,
                   help="simulated seconds per second (default 1, real time; faster paces need a client whose "
                        "clock runs at the same pace, as the end-to-end tests have)")
    p.add_argument("--rate-hz", type=RATE_HZ, default=200.0, help="module sample rate (default 200)")
    p.add_argument("--noise-mg", type=float, help="module white noise per sample (default: the preset's)")
    p.add_argument("--peak-rate-deg-s", type=float, default=np.degrees(DEFAULT_LIMITS.peak_rate_rad_s))
    p.add_argument("--peak-acc-deg-s2", type=float, default=np.degrees(DEFAULT_LIMITS.peak_acc_rad_s2))
    p.add_argument("--lambda1-range", type=float, nargs=2, metavar=("LO", "HI"), help="deg; default unlimited")
    p.add_argument("--lambda2-range", type=float, nargs=2, metavar=("LO", "HI"), help="deg; default unlimited")
    p.add_argument("--can-interface", default="udp_multicast",
                   help="python-can interface of the CAN devices (default udp_multicast; virtual is in-process only)")
    p.add_argument("--can-channel", default="239.74.163.2")
    p.add_argument("--can-node", type=int, default=0x10)
    p.add_argument("--latency-ms", type=float, default=5.0,
                   help="the serial and CAN links' delay of the streams (default 5; 0 with --jitter-ms 0 and "
                        "clock errors 0 is an exact link on one clock)")
    p.add_argument("--jitter-ms", type=float, default=2.0, help="mean random delay on top of the latency (default 2)")
    p.add_argument("--stand-clock-ppm", type=float, default=80.0,
                   help="how fast the stand's clock runs against true time (default 80)")
    p.add_argument("--module-clock-ppm", type=float, default=-40.0,
                   help="how fast the serial module's clock runs (default -40)")
    p.add_argument("--serve-s", type=float, help="stop after this many seconds (default: until interrupted)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from serial import SerialException

    from triadcal.plugins.api import DeviceError
    from triadcal.plugins.can_bus import open_bus

    if len(set(args.devices)) != len(args.devices) or len(STANDS & set(args.devices)) > 1:
        raise CliError("name each device once, and at most one stand")
    if args.mavlink_to is not None and args.link != "udp":
        raise CliError("--mavlink-to needs --link udp")
    if args.time_scale <= 0 or args.rate_hz <= 0 or args.peak_rate_deg_s <= 0 or args.peak_acc_deg_s2 <= 0:
        raise CliError("--time-scale, --rate-hz, --peak-rate-deg-s and --peak-acc-deg-s2 must be positive")
    rng = np.random.default_rng(args.seed)
    changes = {"sample_rate_hz": args.rate_hz, **({"noise_mg": args.noise_mg} if args.noise_mg is not None else {})}
    config = with_overrides(preset(args.preset, rng), **changes)
    limits = StandLimits(args.peak_rate_deg_s * DEG, args.peak_acc_deg_s2 * DEG,
                         _span(args.lambda1_range, "--lambda1-range"), _span(args.lambda2_range, "--lambda2-range"))

    try:
        timing = {device: _link_timing(args, device, rng) for device in args.devices if device in TIMED}
    except ValueError as exc:
        raise CliError(str(exc)) from None

    def can_bus() -> can.BusABC:
        return open_bus(args.can_interface, args.can_channel, device="emulated CAN device")

    try:
        served = serve(args.devices, config, rng, link=args.link, clock=SimClock(args.time_scale), limits=limits,
                       port=args.port, pty_symlinks=args.pty_link, serial_ports=[(u, "") for u in args.serial_port],
                       can_bus=can_bus, can_node=args.can_node, mavlink_to=args.mavlink_to,
                       timing=timing)
    except (DeviceError, OSError, ValueError, SerialException) as exc:
        raise CliError(str(exc)) from None
    stop = threading.Event()
    in_main = threading.current_thread() is threading.main_thread()  # only there may signals be handled
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)} \
        if in_main else {}
    try:
        for device, address in served.addresses.items():
            print(f"{device} {address}", flush=True)
        for device, link in timing.items():
            if link != IDEAL:  # what the streams' time stamps mean, to check a clock map against
                print(f"clock {device} {link.clock_error_ppm:+g} ppm from {link.clock_start_s:.6f} s, "
                      f"link {link.latency_ms:g} ms + {link.jitter_ms:g} ms jitter", flush=True)
        print("ready", flush=True)
        stop.wait(args.serve_s)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        served.close()
    return 0


def _link_timing(args: argparse.Namespace, device: str, rng: np.random.Generator) -> LinkTiming:
    """The device's link and clock; each clock starts at a reading of its own (up to an hour),
    unless all is exact: then the device is on the rig's clock."""
    ppm = args.module_clock_ppm if device.startswith("module") else args.stand_clock_ppm
    if args.latency_ms == args.jitter_ms == ppm == 0:
        return IDEAL
    start = float(rng.spawn(1)[0].uniform(0.0, 3600.0))
    return LinkTiming(args.latency_ms, args.jitter_ms, ppm, start)


def _span(values: Sequence[float] | None, option: str) -> tuple[float, float] | None:
    if values is None:
        return None
    lo, hi = values
    if lo >= hi:
        raise CliError(f"{option}: LO must be below HI, got {lo:g} {hi:g}")
    return lo * DEG, hi * DEG
