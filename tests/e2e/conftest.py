"""The end-to-end tests' emulators in a process of their own (`triadcal emulate`)."""
import queue
import subprocess
import sys
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def emulate():
    """start(*args) runs `triadcal emulate ARGS` in its own process and returns {device: address}
    once it says ready; every process started is stopped at teardown and must have exited cleanly."""
    started = []

    def start(*args: str) -> dict[str, str]:
        process = subprocess.Popen([sys.executable, "-m", "triadcal", "emulate", *args], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, cwd=ROOT)
        lines: queue.Queue = queue.Queue()
        reader = threading.Thread(target=lambda: [lines.put(line.strip()) for line in process.stdout], daemon=True)
        reader.start()
        started.append((process, reader, lines))
        addresses = {}
        while (line := lines.get(timeout=30)) != "ready":  # bounded: queue.Empty fails the test
            device, _, address = line.partition(" ")
            addresses[device] = address
        return addresses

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
