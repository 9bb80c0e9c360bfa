import os

# Before anything imports Qt: no display in CI, and pyqtgraph must pick PySide6.
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")

import gc
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

POSTGRES_SCRIPT = Path(__file__).resolve().parents[1] / ".ci" / "postgres"


@pytest.fixture(autouse=True)
def _private_user_folders(tmp_path, monkeypatch):
    """No test writes into the real per-user folders or picks up a lab's history settings."""
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "home"))
    for name in ("TRIADCAL_DB", "TRIADCAL_STATION"):
        monkeypatch.delenv(name, raising=False)


def pytest_runtest_teardown(item):
    # Once a window exists, cycles are collected only on its GUI thread's timer (app/gui/gc_policy.py),
    # which a test without an event loop never runs: its young garbage is collected here.
    if not gc.isenabled():
        gc.collect(0)


class PostgresServer:
    """A server of .ci/postgres in a folder of its own, which a test may stop and start again."""

    def __init__(self, folder: Path | None = None):
        self.folder = folder
        self.url = ""

    def start(self) -> "PostgresServer":
        done = subprocess.run([str(POSTGRES_SCRIPT), "start", *([str(self.folder)] if self.folder else [])],
                              capture_output=True, text=True, timeout=60)
        if done.returncode:
            _no_server(f"PostgreSQL tests: .ci/postgres start failed: {done.stderr.strip()}")
        exports = dict(item.split("=", 1) for item in done.stdout.split()[1:])
        self.folder = Path(exports["TRIADCAL_TEST_PG_DIR"].strip("'"))
        self.url = exports["TRIADCAL_TEST_PG_URL"].strip("'")
        return self

    def stop(self) -> None:
        subprocess.run([str(POSTGRES_SCRIPT), "stop", str(self.folder)], check=True, timeout=60)

    def remove(self) -> None:
        subprocess.run([str(POSTGRES_SCRIPT), "stop", str(self.folder)], capture_output=True, timeout=60)
        shutil.rmtree(self.folder, ignore_errors=True)


def _in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("true", "1")


def _no_server(reason: str):
    """In CI a missing server is a failure (the PostgreSQL tests must run there); elsewhere a skip."""
    if _in_ci():
        pytest.fail(reason, pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def postgres_server():
    """The server's admin URL: the one .ci/run started (TRIADCAL_TEST_PG_URL), else one started here."""
    if os.environ.get("TRIADCAL_TEST_PG_URL"):
        yield os.environ["TRIADCAL_TEST_PG_URL"]
        return
    if _in_ci():
        _no_server("PostgreSQL tests: TRIADCAL_TEST_PG_URL is not set (.ci/run starts the server)")
    server = PostgresServer().start()
    yield server.url
    server.remove()


def fresh_database(admin_url: str):
    """CREATE DATABASE with a random name; returns (its URL, a function that drops it)."""
    import psycopg
    from sqlalchemy.engine import make_url

    name = f"triadcal_test_{uuid.uuid4().hex[:12]}"
    with psycopg.connect(admin_url, autocommit=True) as admin:
        admin.execute(f'CREATE DATABASE "{name}"')

    def drop():
        with psycopg.connect(admin_url, autocommit=True) as admin:
            admin.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    return make_url(admin_url).set(database=name).render_as_string(hide_password=False), drop


@pytest.fixture
def postgres_url(postgres_server):
    """A fresh, empty database on the test server, dropped afterwards."""
    url, drop = fresh_database(postgres_server)
    yield url
    drop()


@pytest.fixture(params=["sqlite", "postgresql"])
def history_db(request, tmp_path):
    """The history's --db on either backend: a SQLite file, or a fresh PostgreSQL database."""
    if request.param == "sqlite":
        return str(tmp_path / "history.sqlite")
    return request.getfixturevalue("postgres_url")


@pytest.fixture
def own_postgres_server():
    """A server of the test's own, which it may stop and start again (removed afterwards)."""
    server = PostgresServer().start()
    yield server
    server.remove()
