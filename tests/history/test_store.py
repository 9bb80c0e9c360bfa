"""The history store on both backends: a module's calibrations over time, drift, de-duplication,
stations and hashes; the per-user folders."""
import numpy as np
import platformdirs
import pytest

from triadcal.app.history import HistoryError, HistoryStore
from triadcal.app.history.drift import drifts
from triadcal.app.history.fingerprint import document_sha256
from triadcal.app.userdirs import history_db_path, logs_dir, offline_queue_dir, recordings_dir


def test_calibrations_come_back_oldest_first_with_the_drift_of_each_parameter(history_db, module):
    with HistoryStore(history_db) as store:
        for k in (2, 0, 3, 1):  # stored out of order
            store.add(module.calibration(k))
        store.add(module.calibration(0, serial="OTHER"))
        cals = store.calibrations("SN-1")
        assert [c.date_utc[:4] for c in cals] == ["2020", "2021", "2022", "2023"]
        assert store.serials() == ["OTHER", "SN-1"]
        assert store.count() == 5
        back = store.document(cals[0].id)
        assert back.result.flat() == module.calibration(0).result.flat()
        assert back.to_json() == module.calibration(0).to_json()  # the whole file, as issued
    assert list(cals[0].values) == list(module.calibration(0).result.flat())  # the result's order
    by_name = {d.name: d for d in drifts(cals)}
    step = module.W0_STEP_MV
    assert by_name["W0_x"].change == pytest.approx(3 * step)
    assert by_name["W0_x"].change_in_sigma == pytest.approx(3 * step / np.hypot(0.1, 0.1))
    assert by_name["W0_y"].change == pytest.approx(0.0, abs=1e-9)
    assert by_name["alpha_x"].unit == "arcmin" and by_name["K_x"].unit == "mV/g"


def test_the_same_calibration_file_added_twice_is_stored_once(history_db, module):
    with HistoryStore(history_db, station="stand-1") as first, HistoryStore(history_db, station="stand-2") as second:
        stored = first.add(module.calibration(0))
        again = second.add(module.calibration(0))
        other = second.add(module.calibration(1))
        assert stored.new and not again.new and again.id == stored.id
        assert other.new and other.id != stored.id
        assert first.count() == 2


def test_every_record_names_its_station_and_keeps_the_hashes_and_the_report(history_db, module, monkeypatch):
    monkeypatch.setenv("TRIADCAL_STATION", "flash-bench")
    with HistoryStore(history_db) as by_env, HistoryStore(history_db, station="stand-3") as given:
        by_env.add(module.calibration(0), report_file="/lab/r0.pdf", run_sha256="ab" * 32)
        given.add(module.calibration(1))
        first, second = by_env.calibrations("SN-1")
    assert (first.station, second.station) == ("flash-bench", "stand-3")
    assert (first.report_file, first.run_sha256) == ("/lab/r0.pdf", "ab" * 32)
    assert first.content_sha256 == document_sha256(module.calibration(0).to_json())


def test_the_station_defaults_to_the_host_name(tmp_path, module):
    import socket

    with HistoryStore(str(tmp_path / "h.sqlite")) as store:
        store.add(module.calibration(0))
        assert store.calibrations("SN-1")[0].station == socket.gethostname()


def test_the_latest_calibration_is_the_newest_by_date(history_db, module):
    with HistoryStore(history_db) as store:
        for k in (1, 3, 2):
            store.add(module.calibration(k))
        assert store.latest("SN-1").date_utc.startswith("2023")
        assert store.latest("NOPE") is None


def test_a_calibration_with_a_date_that_is_not_iso_is_refused_in_one_line(history_db, module):
    with HistoryStore(history_db) as store:
        with pytest.raises(HistoryError, match="date_utc 'yesterday' is not an ISO 8601 UTC date"):
            store.add(module.calibration(0, date_utc="yesterday"))
        assert store.count() == 0


def test_user_folders_follow_triadcal_home(tmp_path, monkeypatch):
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "home"))
    assert history_db_path() == tmp_path / "home" / "history.sqlite"
    assert offline_queue_dir() == tmp_path / "home" / "offline-queue"
    assert recordings_dir() == tmp_path / "home" / "recordings"
    assert logs_dir() == tmp_path / "home" / "logs"


def test_user_folders_default_to_the_platforms(monkeypatch):
    monkeypatch.delenv("TRIADCAL_HOME", raising=False)
    assert history_db_path() == platformdirs.user_data_path("triadcal", appauthor=False) / "history.sqlite"
    assert recordings_dir().parts[-2:] == ("triadcal", "recordings")
