"""The end-to-end tests' emulators in a process of their own (`triadcal emulate`)."""
import queue
import re
import subprocess
import sys
import threading
from pathlib import Path
from typing import NamedTuple

import pytest

from triadcal.plugins.emulation.timing import DeviceClock, LinkTiming

ROOT = Path(__file__).resolve().parents[2]
CLOCK_LINE = re.compile(r"clock (\S+) ([-+\d.e]+) ppm from ([\d.]+) s, link ([\d.]+) ms \+ ([\d.]+) ms jitter")


class Emulating(NamedTuple):
    """What `triadcal emulate` printed: each device's address, and the clock of each device
    that has one of its own."""

    addresses: dict[str, str]
    clocks: dict[str, DeviceClock]


@pytest.fixture
def emulate():
    """start(*args) runs `triadcal emulate ARGS` in its own process and returns what it printed
    (Emulating) once it says ready; every process started is stopped at teardown and must have
    exited cleanly."""
    started = []

    def start(*args: str) -> Emulating:
        process = subprocess.Popen([sys.executable, "-m", "triadcal", "emulate", *args], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, cwd=ROOT)
        lines: queue.Queue = queue.Queue()
        reader = threading.Thread(target=lambda: [lines.put(line.strip()) for line in process.stdout], daemon=True)
        reader.start()
        started.append((process, reader, lines))
        addresses, clocks = {}, {}
        while (line := lines.get(timeout=30)) != "ready":  # bounded: queue.Empty fails the test
            if clock := CLOCK_LINE.fullmatch(line):
                device, ppm, start_s, latency_ms, jitter_ms = clock.groups()
                link = LinkTiming(float(latency_ms), float(jitter_ms), float(ppm), float(start_s))
                clocks[device] = DeviceClock(link)
            else:
                device, _, address = line.partition(" ")
                addresses[device] = address
        return Emulating(addresses, clocks)

    yield start
    for process, reader, lines in started:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        reader.join(timeout=5)
        assert process.returncode == 0, f"the emulator failed: {list(lines.queue)}"
