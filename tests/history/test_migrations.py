"""Migrations: one path for both backends, a 0.2 file upgraded without loss, a newer schema refused."""
import shutil
import sqlite3
from pathlib import Path

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import create_engine, text

from triadcal.app.history import HistoryError, HistoryStore, parse_target
from triadcal.app.history.migrate import HEAD_REVISION, scripts_head
from triadcal.app.history.schema import metadata

# Made by triadcal 0.2's own store (commit 527200c): SN-OLD calibrated in 2021, 2020 and 2022
# (the 2022 file added twice, which 0.2 stored twice) and SN-OTHER once; 12 parameters each.
LEGACY = Path(__file__).with_name("data") / "history-0.2.sqlite"


def test_a_new_database_is_at_the_newest_revision_and_matches_the_schema(history_db):
    with HistoryStore(history_db) as store:
        assert store.revision() == HEAD_REVISION == scripts_head()
    engine = create_engine(parse_target(history_db).url or f"sqlite:///{history_db}")
    with engine.connect() as connection:
        differences = compare_metadata(MigrationContext.configure(connection), metadata)
    engine.dispose()
    assert differences == []


def test_a_history_of_triadcal_0_2_is_upgraded_without_loss(tmp_path):
    path = tmp_path / "history.sqlite"
    shutil.copy(LEGACY, path)
    before = sqlite3.connect(LEGACY)
    old_rows = before.execute("SELECT id, serial, date_utc, report_file, document FROM calibrations "
                              "ORDER BY id").fetchall()
    old_parameters = before.execute("SELECT calibration_id, name, value, sigma, unit FROM parameters "
                                    "ORDER BY calibration_id, rowid").fetchall()
    before.close()
    with HistoryStore(str(path)) as store:
        assert store.revision() == HEAD_REVISION
        listed = store.calibrations("SN-OLD")
        assert [(c.id, c.date_utc[:4]) for c in listed] == [(2, "2020"), (1, "2021"), (3, "2022")]
        assert [c.report_file for c in listed] == [f"/lab/reports/SN-OLD-{k}.pdf" for k in (0, 1, 2)]
        assert store.serials() == ["SN-OLD", "SN-OTHER"]
        assert store.count() == 4  # the 2022 file stored twice by 0.2 is now one calibration
        for c in listed:
            assert store.document(c.id).to_json()["calibration"]["date_utc"] == c.date_utc
    kept = {row[0] for row in old_rows} - {4}  # 4 repeated 3's file
    after = sqlite3.connect(path)
    assert after.execute("SELECT id, serial, date_utc, report_file, document FROM calibrations ORDER BY id") \
        .fetchall() == [row for row in old_rows if row[0] in kept]
    assert after.execute("SELECT calibration_id, name, value, sigma, unit FROM parameters "
                         "ORDER BY calibration_id, position").fetchall() \
        == [p for p in old_parameters if p[0] in kept]
    assert after.execute("SELECT name FROM sqlite_master WHERE name = 'schema_version'").fetchall() == []


def test_a_database_from_a_newer_triadcal_is_refused(history_db):
    HistoryStore(history_db).close()
    engine = create_engine(parse_target(history_db).url or f"sqlite:///{history_db}")
    with engine.begin() as connection:
        connection.execute(text("UPDATE alembic_version SET version_num = '0099'"))
    engine.dispose()
    with pytest.raises(HistoryError, match="made by a newer triadcal .*'0099'.*update triadcal"):
        HistoryStore(history_db)


def test_a_0_2_file_with_a_schema_version_beyond_0_2_is_refused(tmp_path):
    path = tmp_path / "history.sqlite"
    shutil.copy(LEGACY, path)
    with sqlite3.connect(path) as db:
        db.execute("INSERT INTO schema_version VALUES (3, 'future', '2030-01-01T00:00:00Z')")
    with pytest.raises(HistoryError, match="schema version 3 is newer than this triadcal knows"):
        HistoryStore(str(path))
