"""Saving that survives an unreachable server: a local SQLite queue, sent when the server is back.

A calibration that cannot reach the PostgreSQL server is stored whole (same schema, same
station, same hashes) in a SQLite file in the per-user data folder, one file per server.
The next successful open of that server, or `triadcal history --sync`, sends every queued
record and then removes it from the queue; the server's unique content hash makes a
record sent twice (a crash between the two steps) arrive once. A damaged queue file is moved
aside (salvage.py) and what it still holds is queued again, so it never blocks a save.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from triadcal.app.userdirs import offline_queue_dir
from triadcal.estimator.calfile import CalibrationFile

from .backup import backup_path
from .errors import DamagedHistory, ServerUnreachable
from .fingerprint import file_sha256
from .salvage import move_aside, salvage
from .shown import shown
from .store import HistoryStore, Stored
from .target import Target, as_target

Say = Callable[[str], None]
T = TypeVar("T")


def queue_path(server: Target) -> Path:
    return offline_queue_dir() / f"{server.key()}.sqlite"


def _in_queue(server: Target, station: str | None, say: Say, work: Callable[[HistoryStore], T]) -> T:
    """work(queue) on the server's offline queue. A damaged queue is moved aside, never in the way of a
    save: a new queue takes its place with every record it (and its backup) still holds, and work runs there."""
    path = queue_path(server)
    path.parent.mkdir(parents=True, exist_ok=True)
    target = Target(path=path)
    try:
        with HistoryStore(target, station=station) as queue:
            return work(queue)
    except DamagedHistory as exc:
        if exc.where != target:  # the server's, not the queue's
            raise
        aside = move_aside(path)
        recovered, unreadable = salvage(aside)
        from_backup, _ = salvage(backup_path(aside))
        with HistoryStore(target, station=station) as queue:
            more = sum(queue.put(record).new for record in recovered + from_backup) - len(recovered)
            say(f"{target}: the offline queue was damaged ({exc.reason}); moved aside to {aside.name}; "
                f"{len(recovered)} calibration(s) it still held recovered into a new queue"
                + (f", {more} more from its backup" if more else "")
                + (f"; {unreadable} unreadable (kept in {aside.name})" if unreadable else ""))
            return work(queue)


def sync_queue(store: HistoryStore, say: Say = print) -> int:
    """Send what the queue holds for this store's server; returns how many newly arrived."""
    if not store.target.is_server or not queue_path(store.target).exists():
        return 0

    def send(queue: HistoryStore) -> int:
        records = queue.records()
        arrived = sum(store.put(record).new for record in records)
        queue.remove([record.calibration["content_sha256"] for record in records])
        return arrived

    return _in_queue(store.target, None, say, send)


def open_history(target=None, *, station: str | None = None, say: Say = print) -> HistoryStore:
    """The history; a server's offline queue is sent first."""
    store = HistoryStore(target, station=station)
    try:
        arrived = sync_queue(store, say)
    except BaseException:
        store.close()
        raise
    if arrived:
        say(f"sent {arrived} calibration(s) from the offline queue to {store.target}")
    return store


def save_calibration(cal: CalibrationFile, target=None, *, station: str | None = None, report_file: str | None = None,
                     run_file: Path | None = None, say: Say = print) -> Stored | None:
    """Store a calibration and say where in one line; None when it went to the offline queue."""
    target = as_target(target)
    run_sha256 = file_sha256(run_file) if run_file else None
    try:
        with open_history(target, station=station, say=say) as store:
            stored = store.add(cal, report_file=report_file, run_sha256=run_sha256)
    except ServerUnreachable as exc:
        _in_queue(target, station, say, lambda queue: queue.add(cal, report_file=report_file, run_sha256=run_sha256))
        say(f"{exc}: calibration of {shown(cal.record.serial)} kept in the offline queue {queue_path(target)}; it is "
            f"sent when the server is back (the next save, or triadcal history --sync)")
        return None
    say(f"{'stored' if stored.new else 'already stored:'} calibration {stored.id} of module "
        f"{shown(cal.record.serial)} in {target}")
    return stored
