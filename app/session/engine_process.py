"""The engine in a process of its own (Qt-free): the window's process only draws.

`EngineProcess` spawns a worker process that builds the engine (`factory(*args)`, a picklable
top-level callable) and runs one job at a time on it: a call `engine.<method>(listener, *args)` in
a thread of the worker process, so that Abort and Pause reach the job while it runs. The job reports
to a JobListener (app.session.job_listener) whose calls become events, batched and sent at display
rate (`FLUSH_S`): samples of one batch concatenated, the progress its latest, estimates one per
ESTIMATE_INTERVAL_S of run time, lines and phases in order. The owner drains them with
`poll()`, which never blocks; an engine process that died is reported there in one line.
"""
from __future__ import annotations

import multiprocessing
import queue
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from triadcal.estimator.errors import InputError

from .job_listener import ControlledListener, JobAborted

FLUSH_S = 0.05         # events leave the worker at most 20 times a second
ESTIMATE_INTERVAL_S = 0.1  # run time between the estimates kept: the plots need no more
SHUTDOWN_WAIT_S = 10.0  # a job's stop, the devices' close: then the process is terminated


@dataclass(frozen=True)
class Event:
    """One report of the engine: kind is samples, progress, estimate, message, phase (a job's reports),
    succeeded, failed, aborted (its outcome) or died (the process ended under a job)."""

    kind: str
    job: int
    payload: tuple = ()


class _EventListener(ControlledListener):
    """The running job's JobListener in the worker process: its reports, queued in order and sent
    in batches by the flusher."""

    def __init__(self, job: int, outbox: _Outbox):
        super().__init__()
        self.job = job
        self._outbox = outbox
        self._last_estimate_t = -np.inf

    def on_samples(self, t_s, angles_rad, outputs) -> None:
        if len(t_s):
            self._outbox.put(Event("samples", self.job, (np.array(t_s, dtype=float), np.array(angles_rad, dtype=float),
                                                         np.array(outputs, dtype=float))))

    def on_progress(self, elapsed_s: float, total_s: float, unit: str = "s") -> None:
        self._outbox.put(Event("progress", self.job, (float(elapsed_s), float(total_s), unit)))

    def on_estimate(self, snapshot) -> None:
        t = getattr(snapshot, "t_s", None)
        if t is not None and self._last_estimate_t <= t < self._last_estimate_t + ESTIMATE_INTERVAL_S:
            return
        self._last_estimate_t = -np.inf if t is None else t
        self._outbox.put(Event("estimate", self.job, (snapshot,)))

    def on_message(self, text: str) -> None:
        self._outbox.put(Event("message", self.job, (text,)))

    def on_phase(self, name: str) -> None:
        self._outbox.put(Event("phase", self.job, (name,)))


class _Outbox:
    """Events of the worker, merged where one stands for many, sent every FLUSH_S. Between two events
    that must keep their order (lines, phases, estimates, outcomes), a job's samples become one event
    and its progress reports their latest."""

    MERGED = ("samples", "progress")

    def __init__(self, events: Any):
        self._events = events
        self._pending: list[Event] = []
        self._merging: dict[str, int] = {}  # kind -> index in _pending since the last ordered event
        self._chunks: dict[int, list[tuple]] = {}  # index -> the samples merged there, joined on flush
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._thread = threading.Thread(target=self._flush_every, name="engine-events", daemon=True)
        self._thread.start()

    def put(self, event: Event) -> None:
        with self._lock:
            index = self._merging.get(event.kind)
            if event.kind not in self.MERGED:
                self._pending.append(event)
                self._merging = {}
            elif index is None or self._pending[index].job != event.job:
                self._merging[event.kind] = len(self._pending)
                self._pending.append(event)
            elif event.kind == "samples":
                self._chunks.setdefault(index, [self._pending[index].payload]).append(event.payload)
            else:
                self._pending[index] = event  # only the latest progress matters

    def flush(self) -> None:
        with self._lock:
            batch, chunks = self._pending, self._chunks
            self._pending, self._merging, self._chunks = [], {}, {}
        for index, parts in chunks.items():
            batch[index] = Event("samples", batch[index].job, tuple(np.concatenate(c) for c in zip(*parts)))
        if batch:
            self._events.put(batch)

    def _flush_every(self) -> None:
        while not self._closed.wait(FLUSH_S):
            self.flush()

    def close(self) -> None:
        self._closed.set()
        self._thread.join()
        self.flush()


def failure_lines(exc: Exception) -> tuple[str, str]:
    """(shown, logged): bad input (an InputError) in its own words in both; anything else shown by its
    message's first line and logged with its class, as the traceback's last line says it."""
    if isinstance(exc, InputError):
        return str(exc), str(exc)
    shown = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return shown, traceback.format_exception_only(exc)[-1].strip()


def _serve(factory: Callable[..., Any], args: tuple, commands: Any, events: Any) -> None:
    """The worker process: the engine, then its commands until shutdown."""
    outbox = _Outbox(events)
    engine = factory(*args)
    running: tuple[threading.Thread, _EventListener] | None = None

    def run(job: int, method: str, call_args: tuple, listener: _EventListener) -> None:
        try:
            result = getattr(engine, method)(listener, *call_args)
        except JobAborted:
            outcome = Event("aborted", job)
        except Exception as exc:  # a job's failure is one line for the window, and one for the log
            outcome = Event("failed", job, failure_lines(exc))
        else:
            outcome = Event("aborted", job) if listener.should_stop() else Event("succeeded", job, (result,))
        outbox.put(outcome)
        outbox.flush()

    try:
        while True:
            command, *rest = commands.get()
            if command == "call":
                job, method, call_args = rest
                listener = _EventListener(job, outbox)
                thread = threading.Thread(target=run, args=(job, method, call_args, listener), name=method)
                running = (thread, listener)
                thread.start()
            elif command == "abort" and running is not None:
                running[1].abort()
            elif command == "pause" and running is not None:
                running[1].pause(rest[0])
            elif command == "shutdown":
                break
    finally:
        if running is not None and running[0].is_alive():
            running[1].abort()
            running[0].join(SHUTDOWN_WAIT_S)
        close = getattr(engine, "close", None)
        if close is not None:
            close()
        outbox.close()


class EngineProcess:
    """The window's handle on the engine's process: calls, Abort and Pause go in; events come out."""

    def __init__(self, factory: Callable[..., Any], *args: Any):
        context = multiprocessing.get_context("spawn")  # a fresh interpreter: no Qt, no threads inherited
        self._commands = context.Queue()
        self._events = context.Queue()
        # Not a daemon: the engine starts processes of its own (a session's module filters).
        self._process = context.Process(target=_serve, args=(factory, args, self._commands, self._events),
                                        name="triadcal-engine", daemon=False)
        self._process.start()
        self._jobs = 0
        self._running: int | None = None

    @property
    def busy(self) -> bool:
        return self._running is not None

    def call(self, method: str, *args: Any) -> int:
        """Start `engine.method(listener, *args)` in the worker; returns the job's number."""
        if self._running is not None:
            raise RuntimeError(f"engine: job {self._running} is still running")
        self._jobs += 1
        self._running = self._jobs
        self._commands.put(("call", self._jobs, method, args))
        return self._jobs

    def abort(self) -> None:
        self._commands.put(("abort",))

    def pause(self, paused: bool) -> None:
        self._commands.put(("pause", paused))

    def poll(self) -> list[Event]:
        """Every event that has arrived, in order; never waits."""
        out: list[Event] = []
        while True:
            try:
                out.extend(self._events.get_nowait())
            except queue.Empty:
                break
        for event in out:
            if event.kind in ("succeeded", "failed", "aborted") and event.job == self._running:
                self._running = None
        if self._running is not None and not self._process.is_alive() and not out:
            job, self._running = self._running, None
            out.append(Event("died", job, (f"the engine's process ended unexpectedly (exit code "
                                           f"{self._process.exitcode}); the recording so far is kept",)))
        return out

    def close(self) -> None:
        """Stop the job, close the devices and end the process (terminated if it does not end in time)."""
        if self._process.is_alive():
            self._commands.put(("shutdown",))
            self._process.join(SHUTDOWN_WAIT_S)
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(SHUTDOWN_WAIT_S)
        for q in (self._commands, self._events):
            q.close()
            q.cancel_join_thread()
