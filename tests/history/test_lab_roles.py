"""docs/history.md's lab setup, run on a real server: the owner migrates, the stations add and
read, quality only reads; each refusal is one line."""
import re
from pathlib import Path

import psycopg
import pytest
from sqlalchemy.engine import make_url

from triadcal.app.cli import main
from triadcal.app.history import HistoryError, HistoryStore

DOC = Path(__file__).resolve().parents[2] / "docs" / "history.md"


def lab_sql() -> tuple[list[str], list[str]]:
    """The section's two SQL blocks (in database postgres, then in triadcal), as statements."""
    section = DOC.read_text().split("## A lab's shared history on PostgreSQL")[1]
    blocks = re.findall(r"```sql\n(.*?)```", section, re.S)
    assert len(blocks) == 2
    return tuple([s.strip() for s in block.split(";\n") if s.strip()] for block in blocks)


@pytest.fixture
def lab(postgres_server):
    """The documented roles and database; the role's URL by name. Dropped afterwards."""
    in_postgres, in_triadcal = lab_sql()
    triadcal = make_url(postgres_server).set(database="triadcal").render_as_string(hide_password=False)
    with psycopg.connect(postgres_server, autocommit=True) as admin:
        for statement in in_postgres:
            admin.execute(statement)
    with psycopg.connect(triadcal, autocommit=True) as admin:
        for statement in in_triadcal:
            admin.execute(statement)
    yield lambda role: make_url(triadcal).set(username=f"triadcal_{role}").render_as_string(hide_password=False)
    with psycopg.connect(postgres_server, autocommit=True) as admin:
        admin.execute("DROP DATABASE triadcal WITH (FORCE)")
        for role in ("station", "quality", "owner"):
            admin.execute(f"DROP ROLE triadcal_{role}")


def test_each_role_has_the_rights_the_lab_setup_describes(lab, module, capsys):
    HistoryStore(lab("owner")).close()  # the owner creates the tables
    with HistoryStore(lab("station"), station="stand-2") as station:
        assert station.add(module.calibration(0)).new and station.add(module.calibration(1)).new
    with HistoryStore(lab("quality")) as quality:
        assert [c.station for c in quality.calibrations("SN-1")] == ["stand-2", "stand-2"]
        with pytest.raises(HistoryError, match="permission denied for table"):
            quality.add(module.calibration(2))
    assert main(["history", "--latest", "SN-1", "--format", "firmware", "--db", lab("station")]) == 0
    assert '"date_utc": "2021-06-01T12:00:00Z"' in capsys.readouterr().out
    with psycopg.connect(lab("station")) as station:  # stations add, never change or delete
        with pytest.raises(psycopg.errors.InsufficientPrivilege):
            station.execute("DELETE FROM calibrations")


def test_a_station_cannot_migrate_the_schema_and_says_so_in_one_line(lab, capsys):
    HistoryStore(lab("owner")).close()
    with psycopg.connect(lab("owner"), autocommit=True) as owner:  # as if the schema were older than the station
        owner.execute("UPDATE alembic_version SET version_num = '0002'")
    assert main(["history", "--db", lab("station")]) == 2
    err = capsys.readouterr().err
    assert "must be owner of table" in err and err.count("\n") == 1
