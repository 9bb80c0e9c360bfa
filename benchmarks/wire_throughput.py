"""Throughput of the wire protocols: how many frames per second the pure parsers take,
and how fast the emulators and drivers can run a real link (time scale reached with no
sample lost). Run by hand:

    .venv/bin/python benchmarks/wire_throughput.py
"""
from __future__ import annotations

import time

import numpy as np

from triadcal.estimator.simulate import preset, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import StandState
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.module_serial import protocol as module_p
from triadcal.plugins.module_serial.driver import SerialModule
from triadcal.plugins.stand_can import protocol as can_p
from triadcal.plugins.stand_serial import protocol as stand_p
from triadcal.plugins.stand_serial.driver import SerialStand

N = 20_000


def rate(label, work, n):
    start = time.perf_counter()
    work()
    elapsed = time.perf_counter() - start
    print(f"{label:<44} {n / elapsed:>12,.0f} per s")


def parsers() -> None:
    lines = [stand_p.encode_telemetry(k, k / 100, 123.456789 + k, -45.0, StandState.RUNNING) for k in range(N)]
    rate("stand-serial telemetry lines parsed", lambda: [stand_p.parse_stand_line(x) for x in lines], N)
    stream = b"".join(module_p.encode_sample(k, k / 200, (k, -k, 3 * k)) for k in range(N))

    def decode():
        decoder = module_p.FrameDecoder()
        for i in range(0, len(stream), 4096):
            for frame in decoder.feed(stream[i:i + 4096]):
                module_p.parse_sample(frame.payload)
    rate("module-serial sample frames decoded", decode, N)
    frames = [can_p.encode_angle(0x10, k % 2, k, 12.5) for k in range(N)]
    rate("stand-can telemetry frames decoded", lambda: [can_p.decode(0x10, f) for f in frames], N)


def link(time_scale: float, link_kind: str, seconds: float = 3.0) -> None:
    config = with_overrides(preset("table4-exp1", np.random.default_rng(0)), sample_rate_hz=200.0)
    with serve(["stand-serial", "module-serial"], config, np.random.default_rng(0), link=link_kind,
               clock=SimClock(time_scale)) as served:
        stand = SerialStand(served.addresses["stand-serial"])
        module = SerialModule(served.addresses["module-serial"])
        stand.open(), module.open()
        module.start()
        stand.run_trajectory(HarmonicLaw())
        got = lost = 0
        start = time.monotonic()
        while time.monotonic() - start < seconds:
            time.sleep(0.02)
            a, o = stand.read_angles(), module.read_outputs()
            got += len(o.t_s)
            lost += a.lost + o.lost
        module.stop()
        stand.close(), module.close()
    print(f"{link_kind} link at time scale {time_scale:>4g}: {got / seconds:>8,.0f} module samples/s received "
          f"(x{got / seconds / 200.0:.1f} real time, with the stand's telemetry at 100 Hz), {lost} lost")


if __name__ == "__main__":
    parsers()
    for kind in ("pty", "tcp"):
        for scale in (10, 25, 50, 100):
            link(scale, kind)
