"""Saving that survives an unreachable server: a local SQLite queue, sent when the server is back.

A calibration that cannot reach the PostgreSQL server is stored whole (same schema, same
station, same hashes) in a SQLite file in the per-user data folder, one file per server.
The next successful open of that server, or `triadcal history --sync`, sends every queued
record and then removes it from the queue; the server's unique content hash makes a
record sent twice (a crash between the two steps) arrive once.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from triadcal.app.userdirs import offline_queue_dir
from triadcal.estimator.calfile import CalibrationFile

from .errors import ServerUnreachable
from .fingerprint import file_sha256
from .store import HistoryStore, Stored
from .target import Target, as_target

Say = Callable[[str], None]


def queue_path(server: Target) -> Path:
    return offline_queue_dir() / f"{server.key()}.sqlite"


def _queue(server: Target, station: str | None) -> HistoryStore:
    folder = offline_queue_dir()
    folder.mkdir(parents=True, exist_ok=True)
    return HistoryStore(Target(path=queue_path(server)), station=station)


def sync_queue(store: HistoryStore) -> int:
    """Send what the queue holds for this store's server; returns how many newly arrived."""
    if not store.target.is_server or not queue_path(store.target).exists():
        return 0
    with _queue(store.target, None) as queue:
        records = queue.records()
        arrived = sum(store.put(record).new for record in records)
        queue.remove([record.calibration["content_sha256"] for record in records])
    return arrived


def open_history(target=None, *, station: str | None = None, say: Say = print) -> HistoryStore:
    """The history; a server's offline queue is sent first."""
    store = HistoryStore(target, station=station)
    try:
        arrived = sync_queue(store)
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
        with _queue(target, station) as queue:
            queue.add(cal, report_file=report_file, run_sha256=run_sha256)
        say(f"{exc}: calibration of {cal.record.serial} kept in the offline queue {queue.target}; it is sent "
            f"when the server is back (the next save, or triadcal history --sync)")
        return None
    say(f"{'stored' if stored.new else 'already stored:'} calibration {stored.id} of module {cal.record.serial} "
        f"in {target}")
    return stored
