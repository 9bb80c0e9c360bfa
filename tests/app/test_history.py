"""The history database: migrations, a module's calibrations over time, drift, the command."""
import sqlite3
from dataclasses import replace

import numpy as np
import platformdirs
import pytest

from triadcal.app.cli import main
from triadcal.app.history import HistoryError, HistoryStore
from triadcal.app.history.drift import drifts
from triadcal.app.history.migrations import LATEST_VERSION, MIGRATIONS
from triadcal.app.userdirs import history_db_path, logs_dir, recordings_dir
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.model import MISALIGNMENT_NAMES
from triadcal.estimator.results import CalibrationResult, ParameterSet, parameter_set_from_model
from triadcal.estimator.simulate import random_triad

W0_STEP_MV = 0.35  # the simulated module's bias drift between calibrations
SIGMA = ParameterSet(K_mV_per_g=(0.01,) * 3, W0_mV=(0.1,) * 3,
                     misalignment_arcmin={n: 0.5 for n in MISALIGNMENT_NAMES})


def calibration(k: int, serial="SN-1", method="static") -> CalibrationFile:
    """The k-th yearly calibration of a module whose x bias rises by W0_STEP_MV each time."""
    triad = random_triad(np.random.default_rng(7))
    triad = replace(triad, W0=triad.W0 + np.array([k * W0_STEP_MV, 0, 0]))
    result = CalibrationResult(method, parameter_set_from_model(triad, with_nonlinearity=False), SIGMA, 100.0, 10)
    return CalibrationFile(result, CalibrationRecord(serial, "op", "SDA-15", f"{2020 + k}-06-01T12:00:00Z", "0.1.0"))


def test_a_new_database_has_every_migration_recorded(tmp_path):
    with HistoryStore(tmp_path / "h.sqlite") as store:
        assert store.schema_version() == LATEST_VERSION == len(MIGRATIONS)
    versions = sqlite3.connect(tmp_path / "h.sqlite").execute("SELECT version FROM schema_version").fetchall()
    assert [v for (v,) in versions] == [m[0] for m in MIGRATIONS]


def test_an_old_database_is_upgraded_and_keeps_its_rows(tmp_path):
    path = tmp_path / "old.sqlite"
    db = sqlite3.connect(path)  # a version-1 database written by an earlier triadcal
    db.executescript("CREATE TABLE schema_version (version INTEGER PRIMARY KEY, description TEXT NOT NULL, "
                     "applied_utc TEXT NOT NULL);" + MIGRATIONS[0][2] +
                     "INSERT INTO schema_version VALUES (1, 'v1', '2025-01-01T00:00:00Z');"
                     "INSERT INTO modules VALUES ('OLD-1', '2025-01-01T00:00:00Z');"
                     "INSERT INTO calibrations (serial, date_utc, method, operator, stand, software_version, "
                     "duration_s, samples, document) VALUES ('OLD-1', '2025-01-01T00:00:00Z', 'static', 'x', 'y', "
                     "'0.0.1', 2400, 1, '{}');")
    db.commit()
    db.close()
    with HistoryStore(path) as store:
        assert store.schema_version() == LATEST_VERSION
        old = store.calibrations("OLD-1")
        assert len(old) == 1 and old[0].report_file is None
        store.add(calibration(0, serial="OLD-1"))
        assert [c.date_utc[:4] for c in store.calibrations("OLD-1")] == ["2020", "2025"]


def test_a_database_from_a_newer_triadcal_is_refused(tmp_path):
    path = tmp_path / "new.sqlite"
    HistoryStore(path).close()
    db = sqlite3.connect(path)
    db.execute("INSERT INTO schema_version VALUES (99, 'future', '2030-01-01T00:00:00Z')")
    db.commit()
    db.close()
    with pytest.raises(HistoryError, match="schema version 99 is newer"):
        HistoryStore(path)


def test_a_file_that_is_not_a_database_is_named(tmp_path):
    path = tmp_path / "notes.sqlite"
    path.write_text("shopping list\n" * 100)
    with pytest.raises(HistoryError, match="notes.sqlite: not a triadcal history database"):
        HistoryStore(path)


def test_calibrations_come_back_oldest_first_with_the_drift_of_each_parameter(tmp_path):
    with HistoryStore(tmp_path / "h.sqlite") as store:
        for k in (2, 0, 3, 1):  # stored out of order
            store.add(calibration(k))
        store.add(calibration(0, serial="OTHER"))
        cals = store.calibrations("SN-1")
        assert [c.date_utc[:4] for c in cals] == ["2020", "2021", "2022", "2023"]
        assert store.serials() == ["OTHER", "SN-1"]
        back = store.document(cals[0].id)
        assert back.result.flat() == calibration(0).result.flat()
    by_name = {d.name: d for d in drifts(cals)}
    assert by_name["W0_x"].change == pytest.approx(3 * W0_STEP_MV)
    assert by_name["W0_x"].change_in_sigma == pytest.approx(3 * W0_STEP_MV / np.hypot(0.1, 0.1))
    assert by_name["W0_y"].change == pytest.approx(0.0, abs=1e-9)
    assert by_name["alpha_x"].unit == "arcmin" and by_name["K_x"].unit == "mV/g"


def test_user_folders_follow_triadcal_home(tmp_path, monkeypatch):
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "home"))
    assert history_db_path() == tmp_path / "home" / "history.sqlite"
    assert recordings_dir() == tmp_path / "home" / "recordings"
    assert logs_dir() == tmp_path / "home" / "logs"


def test_user_folders_default_to_the_platforms(monkeypatch):
    monkeypatch.delenv("TRIADCAL_HOME", raising=False)
    assert history_db_path() == platformdirs.user_data_path("triadcal", appauthor=False) / "history.sqlite"
    assert recordings_dir().parts[-2:] == ("triadcal", "recordings")


def test_the_command_adds_lists_and_plots(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "home"))
    paths = [calibration(k).save(tmp_path / f"cal{k}.json") for k in range(3)]
    assert main(["history", "--add", *map(str, paths)]) == 0
    assert (tmp_path / "home" / "history.sqlite").exists()
    capsys.readouterr()
    assert main(["history", "SN-1", "--param", "W0_x", "K_y", "--plot", str(tmp_path / "drift.png")]) == 0
    out = capsys.readouterr().out
    assert "module SN-1: 3 calibration(s)" in out
    w0_row = next(line for line in out.splitlines() if line.startswith("W0_x"))
    assert f"{2 * W0_STEP_MV:+.3f}" in w0_row and "+4.9" in w0_row  # 0.7 mV = 4.9 sigma
    assert (tmp_path / "drift.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, message", [
    (["history", "NOPE"], "no calibrations of module 'NOPE'"),
    (["history", "SN-1", "--param", "K_q"], "--param: no values of K_q"),
    (["history", "--add", "missing.json"], "missing.json: no such file"),
])
def test_the_command_names_what_is_wrong(tmp_path, capsys, argv, message):
    db = tmp_path / "h.sqlite"
    with HistoryStore(db) as store:
        store.add(calibration(0))
    assert main([*argv, "--db", str(db)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_database_path_that_cannot_be_opened_is_named(tmp_path, capsys):
    (tmp_path / "plain-file").write_text("")
    assert main(["history", "SN-1", "--db", str(tmp_path / "plain-file" / "h.sqlite")]) == 2
    assert "cannot open the history database" in capsys.readouterr().err
