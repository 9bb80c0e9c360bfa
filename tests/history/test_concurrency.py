"""Eight stations storing 25 calibrations each into one fresh database at the same moment:
all 200 arrive, none twice, no error, on SQLite (five fresh databases in a row) and on PostgreSQL."""
import subprocess
import sys
from pathlib import Path

import pytest

from triadcal.app.history import HistoryStore

WORKER = Path(__file__).with_name("station_worker.py")
STATIONS, EACH = 8, 25


@pytest.fixture(scope="module")
def stations(tmp_path_factory, module):
    """Eight station processes, each with 25 calibration files of its own module, ready to go
    (started once: both tests use them)."""
    tmp_path = tmp_path_factory.mktemp("stations")
    processes = []
    for s in range(STATIONS):
        paths = [module.calibration(30 + k, serial=f"SN-{s}").save(tmp_path / f"s{s}-{k}.json") for k in range(EACH)]
        processes.append(subprocess.Popen([sys.executable, str(WORKER), f"stand-{s}", *map(str, paths)],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                          text=True))
    for process in processes:
        assert process.stdout.readline() == "ready\n", process.communicate()[1]
    yield processes
    for process in processes:
        process.stdin.close()
        assert process.wait(timeout=60) == 0
        assert process.stderr.read() == ""


def store_at_once(processes, db: str) -> None:
    for process in processes:  # every station starts on the same line
        process.stdin.write(db + "\n")
        process.stdin.flush()
    for process in processes:
        assert process.stdout.readline() == "done\n", process.communicate()[1]


def assert_all_arrived_once(db: str, module) -> None:
    with HistoryStore(db) as store:
        assert store.count() == STATIONS * EACH
        assert store.serials() == [f"SN-{s}" for s in range(STATIONS)]
        for s in range(STATIONS):
            listed = store.calibrations(f"SN-{s}")
            assert {c.station for c in listed} == {f"stand-{s}"}
            expected = [module.calibration(30 + k, serial=f"SN-{s}").result.flat()["W0_x"] for k in range(EACH)]
            assert [c.values["W0_x"] for c in listed] == pytest.approx(expected, abs=1e-12)


def test_eight_stations_into_a_fresh_sqlite_file_five_times_in_a_row(stations, tmp_path, module):
    for round_ in range(5):
        db = str(tmp_path / f"round{round_}.sqlite")
        store_at_once(stations, db)
        assert_all_arrived_once(db, module)


def test_eight_stations_into_a_fresh_postgresql_database(stations, postgres_url, module):
    store_at_once(stations, postgres_url)
    assert_all_arrived_once(postgres_url, module)
