"""Copy every calibration of one history into another (e.g. a SQLite file into a lab's server)."""
from __future__ import annotations

from dataclasses import dataclass

from .store import HistoryStore


@dataclass(frozen=True)
class Copied:
    source: int   # calibrations in the source
    added: int    # newly stored in the target
    present: int  # already in the target (the same calibration file)
    found: int    # of the source's calibrations, how many the target holds afterwards


def copy_records(source: HistoryStore, target: HistoryStore) -> Copied:
    records = source.records()
    added = sum(target.put(record).new for record in records)
    found = target.count_of([record.calibration["content_sha256"] for record in records])
    return Copied(len(records), added, len(records) - added, found)
