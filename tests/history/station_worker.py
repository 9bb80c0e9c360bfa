"""One station of tests/history/test_concurrency.py, in a process of its own.

    python station_worker.py STATION CAL.json ...

Loads the calibration files, prints "ready", then for every database (path or URL) read
from stdin opens it (the first openers of a fresh database race to create its schema),
stores each file there and prints "done". A failure ends the process with its traceback
on stderr.
"""
import sys

from triadcal.app.history import HistoryStore
from triadcal.estimator.calfile import CalibrationFile

station, *paths = sys.argv[1:]
files = [CalibrationFile.load(path) for path in paths]
print("ready", flush=True)
# Eight writers on one SQLite file take turns; on a loaded 2-core machine a station has waited
# past the store's 15 s for its turn (a clear error, but not this test's question: whether
# every row arrives once). The wait is the store's own setting, given room here.
LOCK_WAIT_S = 120.0

for line in sys.stdin:
    with HistoryStore(line.strip(), station=station, lock_wait_s=LOCK_WAIT_S) as store:
        for cal in files:
            store.add(cal)
    print("done", flush=True)
