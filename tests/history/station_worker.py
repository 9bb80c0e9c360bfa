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
for line in sys.stdin:
    with HistoryStore(line.strip(), station=station) as store:
        for cal in files:
            store.add(cal)
    print("done", flush=True)
