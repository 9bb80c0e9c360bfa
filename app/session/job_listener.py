"""The contract between a job and whoever runs it (Qt-free).

A job is a plain callable `job(listener) -> result` that runs in a worker thread and knows
nothing of Qt; it reports to and asks its `JobListener` from that thread. The GUI's
listener is app.session.engine_process's, which sends its calls to the window as events; a test may pass
any object with these methods.

Pause holds the job's processing, not the stand: a real stand keeps moving while the job
is paused (a trajectory cannot be resumed halfway through its law), the devices' links queue
the streams meanwhile and the job catches up on resume; a pause longer than the links
can buffer loses samples, counted as lost. Nothing is commanded to the stand on pause:
abort is the way to stop it. (With the simulated devices in instant mode the clock moves
only as the devices are read, so a pause holds the simulation too.)
"""
from __future__ import annotations

import threading
from typing import Protocol


class JobAborted(Exception):
    """The job stopped because its listener asked it to (the operator's abort): not a failure."""


class JobListener(Protocol):
    def on_samples(self, t_s, angles_rad, outputs) -> None:
        """Aligned samples: run times (n,), angle readings (n, 2) rad, outputs (n, 3)."""

    def on_progress(self, elapsed_s: float, total_s: float, unit: str = "s") -> None:
        """How far the current step is (in seconds of run time, or the `unit` counted, e.g.
        "modules"); a smaller elapsed value is the next step starting."""

    def on_estimate(self, snapshot) -> None:
        """A live filter's snapshot (a DynamicSnapshot or any immutable estimate report)."""

    def on_message(self, text: str) -> None:
        """One line for the log."""

    def on_phase(self, name: str) -> None:
        """What runs from now on, e.g. "dynamic procedure": the progress line's label."""

    def hold_while_paused(self) -> None:
        """Return at once unless paused; while paused, block (in the job's thread) until resumed
        or aborted. Jobs call it between chunks of work."""

    def should_stop(self) -> bool:
        """True once abort was requested; never blocks."""

    @property
    def abort_event(self) -> threading.Event:
        """Set on abort: what the procedure runner polls (app.session.runner)."""


class ControlledListener:
    """A JobListener that reports nothing (subclasses show what they need to) and is told to abort
    or pause from another thread (the operator's Abort and Pause, Ctrl-C)."""

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._resumed = threading.Event()
        self._resumed.set()

    def on_samples(self, t_s, angles_rad, outputs) -> None:
        pass

    def on_progress(self, elapsed_s: float, total_s: float, unit: str = "s") -> None:
        pass

    def on_estimate(self, snapshot) -> None:
        pass

    def on_message(self, text: str) -> None:
        pass

    def on_phase(self, name: str) -> None:
        pass

    def hold_while_paused(self) -> None:
        while not self._resumed.wait(0.05):
            if self._stop.is_set():
                return

    def should_stop(self) -> bool:
        return self._stop.is_set()

    @property
    def abort_event(self) -> threading.Event:
        return self._stop

    def abort(self) -> None:
        """Thread-safe: the job sees it at its next check; a paused job is released."""
        self._stop.set()
        self._resumed.set()

    def pause(self, paused: bool) -> None:
        """Thread-safe pause and resume."""
        (self._resumed.clear if paused else self._resumed.set)()


def check_abort(listener: JobListener) -> None:
    """Between chunks of work: wait out a pause, then raise JobAborted on an abort."""
    if should_stop_after_pause(listener):
        raise JobAborted()


def should_stop_after_pause(listener: JobListener) -> bool:
    """For a calculation's own stop callback: waits out a pause, then says whether to stop."""
    listener.hold_while_paused()
    return listener.should_stop()
