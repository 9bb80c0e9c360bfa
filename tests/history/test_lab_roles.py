"""docs/history.md's lab setup, run on a real server: the owner migrates and maps the station roles,
each station adds and reads only as itself, quality only reads; a forged record is never served;
each refusal is one line."""
import json
import re
from pathlib import Path

import psycopg
import pytest
from psycopg.types.json import Jsonb
from sqlalchemy.engine import make_url

from triadcal.app.cli import main
from triadcal.app.history import HistoryError, HistoryStore

DOC = Path(__file__).resolve().parents[2] / "docs" / "history.md"


def lab_sql() -> tuple[list[str], ...]:
    """The section's SQL blocks: in database postgres, then in triadcal, then the owner's station_roles."""
    section = DOC.read_text().split("## A lab's shared history on PostgreSQL")[1]
    blocks = re.findall(r"```sql\n(.*?)```", section, re.S)
    assert len(blocks) == 3
    return tuple([s.strip() for s in block.split(";\n") if s.strip()] for block in blocks)


def _run(url: str, statements: list[str]) -> None:
    with psycopg.connect(url, autocommit=True) as connection:
        for statement in statements:
            connection.execute(statement)


@pytest.fixture
def lab(postgres_server):
    """The documented roles, database and station mapping; the role's URL by name. Dropped afterwards."""
    in_postgres, in_triadcal, as_owner = lab_sql()
    roles = re.findall(r"CREATE ROLE (\w+)", " ".join(in_postgres))
    triadcal = make_url(postgres_server).set(database="triadcal").render_as_string(hide_password=False)
    _run(postgres_server, in_postgres)
    _run(triadcal, in_triadcal)

    def url(role: str) -> str:
        return make_url(triadcal).set(username=f"triadcal_{role}").render_as_string(hide_password=False)

    HistoryStore(url("owner")).close()  # the owner creates the tables, then maps the stations
    _run(url("owner"), as_owner)
    yield url
    _run(postgres_server, ["DROP DATABASE triadcal WITH (FORCE)", *(f"DROP ROLE {r}" for r in reversed(roles))])


def test_each_role_has_the_rights_the_lab_setup_describes(lab, module, capsys):
    with HistoryStore(lab("stand_2"), station="typo") as station:  # the role's station, whatever is said
        assert station.add(module.calibration(0)).new and station.add(module.calibration(1)).new
    with HistoryStore(lab("quality")) as quality:
        assert [c.station for c in quality.calibrations("SN-1")] == ["stand-2", "stand-2"]
        with pytest.raises(HistoryError, match="permission denied for table"):
            quality.add(module.calibration(2))
    assert main(["history", "--latest", "SN-1", "--format", "firmware", "--db", lab("flash")]) == 0
    assert '"date_utc": "2021-06-01T12:00:00Z"' in capsys.readouterr().out
    with psycopg.connect(lab("stand_2")) as station:  # stations add, never change or delete
        with pytest.raises(psycopg.errors.InsufficientPrivilege):
            station.execute("DELETE FROM calibrations")


def test_a_station_cannot_migrate_the_schema_and_says_so_in_one_line(lab, capsys):
    with psycopg.connect(lab("owner"), autocommit=True) as owner:  # as if the schema were older than the station
        owner.execute("UPDATE alembic_version SET version_num = '0002'")
    assert main(["history", "--db", lab("stand_1")]) == 2
    err = capsys.readouterr().err
    assert "must be owner of table" in err and err.count("\n") == 1


def _forged_row(module, station: str) -> dict:
    """A whole record as a hostile client would insert it: K = 100 mV/g, a future date, a made-up hash."""
    document = module.calibration(0, date_utc="2099-01-01T00:00:00Z").to_json()
    document["K_mV_per_g"] = [100.0, 100.0, 100.0]
    block = document["calibration"]
    return {"serial": "SN-1", "date_utc": block["date_utc"], "method": "static", "operator": "op",
            "stand": block["stand"], "software_version": "0.1.0", "duration_s": 100.0, "samples": 10,
            "run_file": None, "document": Jsonb(document), "station": station, "content_sha256": "forged"}


def _insert(connection, table: str, row: dict):
    columns = ", ".join(row)
    values = ", ".join(f"%({k})s" for k in row)
    return connection.execute(f"INSERT INTO {table} ({columns}) VALUES ({values})", row)


def test_a_station_writes_only_its_own_records(lab, module):
    with HistoryStore(lab("stand_1")) as stand_1:
        theirs = stand_1.add(module.calibration(0)).id
    with psycopg.connect(lab("stand_2")) as stand_2:
        with pytest.raises(psycopg.errors.InsufficientPrivilege, match="row-level security"):
            _insert(stand_2, "parameters", {"calibration_id": theirs, "name": "K_xy", "value": 1.0, "unit": "1/g"})
    with psycopg.connect(lab("stand_2")) as stand_2:
        with pytest.raises(psycopg.errors.InsufficientPrivilege, match="row-level security"):
            _insert(stand_2, "calibrations", _forged_row(module, "stand-1"))
    with psycopg.connect(lab("stand_2")) as stand_2:
        with pytest.raises(psycopg.errors.InsufficientPrivilege, match="row-level security"):
            _insert(stand_2, "station_roles", {"role_name": "triadcal_stand_2", "station": "stand-1"})
    with HistoryStore(lab("flash")) as unmapped:
        with pytest.raises(HistoryError, match="row-level security.*stores only its own station's") as refused:
            unmapped.add(module.calibration(1))
    assert "\n" not in str(refused.value)
    with HistoryStore(lab("quality")) as quality:
        assert [(c.id, c.station) for c in quality.calibrations("SN-1")] == [(theirs, "stand-1")]
        assert quality.document(theirs).result.flat() == module.calibration(0).result.flat()


def test_a_forged_record_is_never_served_to_a_flashing_station(lab, module, capsys):
    with HistoryStore(lab("stand_1")) as stand_1:
        stand_1.add(module.calibration(0))
    with psycopg.connect(lab("stand_1")) as stand_1:  # its own station's name: the policy lets it in
        _insert(stand_1, "calibrations", _forged_row(module, "stand-1"))
    assert main(["history", "--latest", "SN-1", "--format", "firmware", "--db", lab("flash")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert re.search(r"calibration \d+ of SN-1 \(station stand-1\): its content does not match its "
                     r"content_sha256", captured.err)
    assert main(["history", "SN-1", "--db", lab("quality")]) == 2
    assert "does not match its content_sha256" in capsys.readouterr().err
    with psycopg.connect(lab("owner")) as owner:  # the owner removes it, as the line says
        owner.execute("DELETE FROM calibrations WHERE content_sha256 = 'forged'")
    assert main(["history", "--latest", "SN-1", "--format", "firmware", "--db", lab("flash")]) == 0
    assert json.loads(capsys.readouterr().out)["date_utc"] == "2020-06-01T12:00:00Z"


def test_a_queued_calibration_is_sent_under_the_roles_station(lab, module):
    from triadcal.app.history import parse_target
    from triadcal.app.history.offline import open_history, queue_path

    queue = queue_path(parse_target(lab("stand_2")))
    queue.parent.mkdir(parents=True, exist_ok=True)
    with HistoryStore(str(queue), station="laptop-7") as waiting:  # queued under the host's name
        waiting.add(module.calibration(0))
    said = []
    open_history(lab("stand_2"), say=said.append).close()
    assert said == [f"sent 1 calibration(s) from the offline queue to {parse_target(lab('stand_2'))}"]
    with HistoryStore(lab("quality")) as quality:
        assert [c.station for c in quality.calibrations("SN-1")] == ["stand-2"]
