"""What a conformance test needs besides the device: how it was connected, and bounded
waits on its streams.

Instant devices (a ManualClock that reads advance, or an InstantLink) never wait: every
read brings new data. A live stream (an emulator on its own thread, real bytes on a pty
or a socket) is polled until the condition holds, bounded in real time.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from triadcal.plugins.api import Device, DeviceContext


def _nothing() -> None:
    pass


@dataclass
class Connection:
    """A device under test and the means to exercise it; a plugin's test builds one.

    device: created (by the plugin's factory, `Conformance.create`, or its driver class)
        and not yet opened; the suite opens and closes it.
    context: the DeviceContext it was created with (its clock stamps the readings).
    drop_link: breaks the link under the open device (an emulator's disconnect()); None
        if this connection cannot, and the dropped-link test is skipped.
    after_start: for a module, whatever else makes its stream flow after start()
        (a replay module plays while its replay stand runs).
    poll_s: real seconds between two reads of a live stream whose reads return at once;
        0 for instant devices and for drivers whose read waits for data itself.
    timeout_s: real seconds any wait may take before the test fails.
    """

    device: Device
    context: DeviceContext
    drop_link: Callable[[], None] | None = None
    after_start: Callable[[], None] = _nothing
    poll_s: float = 0.0
    timeout_s: float = 5.0


def wait_until(predicate, timeout_s: float = 5.0, what: str = "the condition", poll_s: float = 0.01):
    """Calls predicate() until it returns something true, and returns that; fails after
    timeout_s of real time. An exception from predicate() propagates."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        if poll_s:
            time.sleep(poll_s)  # a live stream: let the bytes arrive
    raise AssertionError(f"{what} did not happen within {timeout_s} s")


def collect(read, predicate, timeout_s: float = 5.0, poll_s: float = 0.01):
    """Reads blocks from read() (AngleBlocks or OutputBlocks) until predicate(t, values)
    holds for all of them together; returns (t, values, lost)."""
    ts, values, lost = [], [], [0]

    def more():
        block = read()
        ts.append(block.t_s)
        values.append(block.angles_rad if hasattr(block, "angles_rad") else block.outputs)
        lost[0] += block.lost
        return predicate(np.concatenate(ts), np.vstack(values))

    wait_until(more, timeout_s, "enough readings", poll_s)
    return np.concatenate(ts), np.vstack(values), lost[0]


def read_apart(read, count: int, poll_s: float = 0.0) -> list:
    """`count` results of read(), poll_s real seconds apart (a live stream needs the time to show
    what it would still send; an instant one advances its clock on each read)."""
    results = []
    for k in range(count):
        if k and poll_s:
            time.sleep(poll_s)
        results.append(read())
    return results


def read_until_error(read, timeout_s: float = 5.0, poll_s: float = 0.01) -> Exception:
    """Reads until read() raises, and returns what it raised; fails if it never does."""
    raised = []

    def ended():
        try:
            read()
        except Exception as exc:  # noqa: BLE001 - the caller checks what it is
            raised.append(exc)
        return raised

    wait_until(ended, timeout_s, "the error that ends the stream", poll_s)
    return raised[0]
