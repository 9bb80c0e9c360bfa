"""A record altered or forged outside triadcal (its file, its hash, its columns or its parameter rows)
is refused in one line naming it wherever it is read, on both backends: never listed, never served."""
import json

import pytest
from sqlalchemy import create_engine, insert, select, update

from triadcal.app.cli import main
from triadcal.app.history import HistoryStore, parse_target
from triadcal.app.history.schema import calibrations, modules, parameters


def _k_of_100(connection, row):
    document = dict(row.document, K_mV_per_g=[100.0, 100.0, 100.0])
    connection.execute(update(calibrations).where(calibrations.c.id == row.id).values(document=document))


def _hash_only(connection, row):
    connection.execute(update(calibrations).where(calibrations.c.id == row.id).values(content_sha256="forged"))


def _serial_of_another_module(connection, row):
    connection.execute(insert(modules).values(serial="SN-2", first_seen_utc=row.date_utc))
    connection.execute(update(calibrations).where(calibrations.c.id == row.id).values(serial="SN-2"))


def _parameter_value(connection, row):
    connection.execute(update(parameters).where((parameters.c.calibration_id == row.id) & (parameters.c.name == "K_x"))
                       .values(value=100.0))


def _parameter_added(connection, row):
    connection.execute(insert(parameters).values(calibration_id=row.id, name="K_xy", value=1.0, unit="1/g"))


TAMPERING = {
    _k_of_100: ("SN-1", "its content does not match its content_sha256"),
    _hash_only: ("SN-1", "its content does not match its content_sha256"),
    _serial_of_another_module: ("SN-2", "its serial differ from its calibration file"),
    _parameter_value: ("SN-1", "its parameter rows differ from its calibration file"),
    _parameter_added: ("SN-1", "its parameter rows differ from its calibration file"),
}


@pytest.mark.parametrize("tamper", TAMPERING, ids=lambda f: f.__name__.strip("_"))
def test_a_tampered_record_is_refused_wherever_it_is_read(history_db, module, tamper, tmp_path, capsys):
    with HistoryStore(history_db, station="stand-1") as store:
        store.add(module.calibration(0))
        newest = store.add(module.calibration(1)).id
    engine = create_engine(parse_target(history_db).url or f"sqlite:///{history_db}")
    with engine.begin() as connection:
        tamper(connection, connection.execute(select(calibrations).where(calibrations.c.id == newest)).one())
    engine.dispose()
    serial, reason = TAMPERING[tamper]
    for argv in (["--latest", serial, "--format", "firmware"], ["--latest", serial], [serial],
                 ["--copy-to", str(tmp_path / "copy.sqlite")]):
        assert main(["history", *argv, "--db", history_db]) == 2
        captured = capsys.readouterr()
        assert captured.out == "" and captured.err.count("\n") == 1, argv
        assert f"calibration {newest} of {serial} (station stand-1): {reason}" in captured.err, argv
    with HistoryStore(str(tmp_path / "copy.sqlite")) as copy:
        assert copy.count() == 0  # nothing copied of a history that holds a forged record


def test_an_untouched_history_reads_as_it_was_stored(history_db, module, capsys):
    with HistoryStore(history_db) as store:
        store.add(module.calibration(0))
    assert main(["history", "--latest", "SN-1", "--db", history_db]) == 0
    assert json.loads(capsys.readouterr().out) == module.calibration(0).to_json()
