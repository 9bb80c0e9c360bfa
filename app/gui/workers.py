"""Workers: Qt-free jobs (acquisition runs, calibrations) run in a QThread, reported by typed signals.

The Worker is the GUI's JobListener (app.session.job_listener): it turns the job's calls
into queued signals for the GUI thread; what it emits are copies or immutable objects,
never views of buffers the job reuses. Abort and pause are threading.Events, since the
worker's thread is busy inside the job and would not see a queued request until the job ends.
"""
from __future__ import annotations

import threading
import traceback
from collections.abc import Callable

import numpy as np
from PySide6.QtCore import QObject, Qt, QThread, Signal, Slot

from triadcal.app.session.job_listener import JobAborted
from triadcal.app.session.live_buffer import LiveBuffer
from triadcal.estimator.errors import InputError

SNAPSHOT_INTERVAL_S = 0.1  # run time between the snapshots and progress reports sent to the GUI


class Worker(QObject):
    """Runs one job in the thread it was moved to, as its JobListener; emits its reports and its outcome."""

    latest = Signal(float, object, object)    # the newest sample: t, angle readings (2,) rad, outputs (3,)
    progress = Signal(float, float, str)      # elapsed, total, their unit ("s", "modules")
    estimate = Signal(object)                 # a DynamicSnapshot or any immutable estimate report
    message = Signal(str)
    phase = Signal(str)                       # what runs from now on
    succeeded = Signal(object)                # the job's result
    failed = Signal(str)                      # one line: what went wrong
    aborted = Signal()
    done = Signal()                           # after any of the three above

    def __init__(self, job: Callable[[Worker], object], name: str = "job", buffer: LiveBuffer | None = None):
        super().__init__()
        self._job = job
        self.name = name
        self.buffer = buffer
        self._stop = threading.Event()
        self._resumed = threading.Event()
        self._resumed.set()
        self._last_snapshot_t = self._last_progress_s = self._last_latest_t = -np.inf

    # The JobListener the job calls (from the worker's thread).
    def on_samples(self, t_s, angles_rad, outputs) -> None:
        """Samples go into the live buffer here, in the worker's thread; the GUI's redraw
        timer copies them out. Only the newest sample travels as a signal, for the readouts."""
        if len(t_s) == 0:
            return
        if self.buffer is not None:
            self.buffer.append(t_s, angles_rad, outputs)
        t = float(t_s[-1])
        if self._last_latest_t <= t < self._last_latest_t + SNAPSHOT_INTERVAL_S:
            return  # readouts ten times a second are plenty
        self._last_latest_t = t
        self.latest.emit(float(t_s[-1]), np.array(angles_rad[-1], copy=True), np.array(outputs[-1], copy=True))

    def on_progress(self, elapsed_s: float, total_s: float, unit: str = "s") -> None:
        if self._last_progress_s <= elapsed_s < min(total_s, self._last_progress_s + SNAPSHOT_INTERVAL_S):
            return  # (a smaller elapsed time is the next procedure starting: always shown)
        self._last_progress_s = elapsed_s
        self.progress.emit(float(elapsed_s), float(total_s), unit)

    def on_estimate(self, snapshot) -> None:
        """Estimates change slowly: one snapshot per SNAPSHOT_INTERVAL_S of run time is
        plenty for the plots, and spares the GUI thread a hundred signals a second."""
        t = getattr(snapshot, "t_s", None)
        if t is not None and self._last_snapshot_t <= t < self._last_snapshot_t + SNAPSHOT_INTERVAL_S:
            return
        self._last_snapshot_t = -np.inf if t is None else t
        self.estimate.emit(snapshot)

    def on_message(self, text: str) -> None:
        self.message.emit(text)

    def on_phase(self, name: str) -> None:
        self.phase.emit(name)

    def hold_while_paused(self) -> None:
        """While paused, holds the job here (in the worker's thread) until resumed or aborted."""
        while not self._resumed.wait(0.05):
            if self._stop.is_set():
                return

    def should_stop(self) -> bool:
        return self._stop.is_set()

    @property
    def abort_event(self) -> threading.Event:
        return self._stop

    def request_stop(self) -> None:
        """Thread-safe: the job sees it at its next check; a paused job is released."""
        self._stop.set()

    def set_paused(self, paused: bool) -> None:
        """Thread-safe pause and resume."""
        (self._resumed.clear if paused else self._resumed.set)()

    @Slot()
    def run(self) -> None:
        try:
            result = self._job(self)
        except JobAborted:
            self.aborted.emit()
        except InputError as exc:  # the user's to correct: its message says all, without the class
            self.message.emit(f"{self.name} failed: {exc}")
            self.failed.emit(str(exc))
        except Exception as exc:  # a job's failure is shown as one line, and logged in full
            self.message.emit(f"{self.name} failed: {traceback.format_exc(limit=4).strip().splitlines()[-1]}")
            self.failed.emit(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        else:
            if self._stop.is_set():
                self.aborted.emit()
            else:
                self.succeeded.emit(result)
        self.done.emit()


class WorkerThread(QObject):
    """A QThread with one Worker: start(), stop() (abort, quit, wait). Owners call stop() on close."""

    def __init__(self, job: Callable[[Worker], object], name: str = "job", buffer: LiveBuffer | None = None,
                 parent: QObject | None = None):
        super().__init__(parent)
        self.thread = QThread()
        self.thread.setObjectName(name)
        self.worker = Worker(job, name, buffer)
        self.worker.moveToThread(self.thread)
        self.thread.started.connect(self.worker.run)
        # Direct: quit from the worker's own thread, so that the GUI may wait() on it at once.
        self.worker.done.connect(self.thread.quit, Qt.DirectConnection)

    def start(self) -> None:
        self.thread.start()

    def stop(self, timeout_ms: int = 10000) -> bool:
        """Ask the job to stop and wait for the thread; True when it ended in time."""
        self.worker.request_stop()
        self.thread.quit()
        return self.thread.wait(timeout_ms)
