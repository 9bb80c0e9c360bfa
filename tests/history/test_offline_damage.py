"""A damaged offline queue never blocks a save: it is moved aside (renamed, kept whole), saving goes on,
the calibrations it still holds are queued again and sent, and one line says so."""
import os
import re
import sqlite3

from triadcal.app.history import HistoryStore, parse_target
from triadcal.app.history.offline import queue_path, save_calibration

UNREACHABLE = "postgresql://station@/triadcal?host=/nonexistent-socket-folder"


def _queue_of(url: str, module, years: range, station: str = "stand-1"):
    """The offline queue of `url` holding these calibrations, as saves made while the server was down."""
    queue = queue_path(parse_target(url))
    queue.parent.mkdir(parents=True, exist_ok=True)
    with HistoryStore(str(queue), station=station) as waiting:
        for k in years:
            waiting.add(module.calibration(k))
    return queue


def _damage_the_page_holding(path, text: bytes) -> None:
    data = path.read_bytes()
    page_size = sqlite3.connect(path).execute("PRAGMA page_size").fetchone()[0]
    start = data.index(text) // page_size * page_size
    with open(path, "r+b") as stream:
        stream.seek(start + 8)
        stream.write(os.urandom(page_size - 8))


def test_a_damaged_queue_is_moved_aside_and_what_it_holds_is_sent(postgres_url, module):
    queue = _queue_of(postgres_url, module, range(12))
    _damage_the_page_holding(queue, b'"date_utc": "2025-06-01T12:00:00Z"')  # calibration 5's file
    damaged = queue.read_bytes()
    said = []
    stored = save_calibration(module.calibration(12), postgres_url, station="stand-1", say=said.append)
    assert stored is not None and stored.new  # the server is up: the save is not blocked
    asides = list(queue.parent.glob(f"{queue.stem}.damaged-*.sqlite"))
    assert len(asides) == 1 and asides[0].read_bytes() == damaged  # kept as it was, beside the new queue
    line = next(s for s in said if "offline queue was damaged" in s)
    assert "\n" not in line and f"moved aside to {asides[0].name}" in line
    recovered = int(re.search(r"; (\d+) calibration\(s\) it still held recovered into a new queue", line)[1])
    assert 6 <= recovered < 12
    with HistoryStore(postgres_url) as server:
        listed = server.calibrations("SN-1")
    dates = {c.date_utc[:4] for c in listed}
    assert len(listed) == recovered + 1 and "2025" not in dates and "2032" in dates
    assert {c.station for c in listed} == {"stand-1"}
    with HistoryStore(str(queue)) as new_queue:
        assert new_queue.count() == 0  # all sent


def test_a_queue_that_is_no_database_at_all_is_moved_aside_and_the_save_queued(module):
    queue = _queue_of(UNREACHABLE, module, range(3))
    queue.write_bytes(os.urandom(8192))
    said = []
    assert save_calibration(module.calibration(3), UNREACHABLE, station="stand-1", say=said.append) is None
    assert len(said) == 2 and "the offline queue was damaged (file is not a database)" in said[0]
    assert "0 calibration(s) it still held recovered" in said[0] and "kept in the offline queue" in said[1]
    assert len(list(queue.parent.glob(f"{queue.stem}.damaged-*.sqlite"))) == 1
    with HistoryStore(str(queue)) as new_queue:
        assert [c.date_utc[:4] for c in new_queue.calibrations("SN-1")] == ["2023"]
