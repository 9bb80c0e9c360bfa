"""A SQLite history on a read-only mount, or a file of another user: read without writing anything
(no migration, no WAL set-up, no backup refresh); a store is refused in one line.

The tests run as root here, which ignores permission bits: the command is run in a forked child
that has dropped to an unprivileged uid (nobody), so a 0555 folder and a 0444 file are really
read-only to it. Everything the child runs is imported first: after the drop it cannot read the
interpreter's standard library under /root."""
import contextlib
import encodings.utf_8_sig  # noqa: F401 -- calibration files are read with it, after the drop
import io
import os
import shutil
import tempfile
import traceback  # noqa: F401 -- used by the child after the drop
from pathlib import Path

import pytest

import triadcal.app.commands.history  # noqa: F401 -- imported by main() after the drop otherwise
from triadcal.app.cli import main
from triadcal.app.history import HistoryStore
from triadcal.app.history.backup import backup_path

NOBODY = 65534


def unprivileged(argv: list[str]) -> tuple[int, str, str]:
    """main(argv) as a user the permissions hold for: (exit status, stdout, stderr)."""
    if os.geteuid() != 0:
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            return main(argv), out.getvalue(), err.getvalue()
    readers, writers = zip(os.pipe(), os.pipe())
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        status = 99
        try:
            os.setgid(NOBODY)
            os.setuid(NOBODY)
            with open(writers[0], "w") as out, open(writers[1], "w") as err:
                with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                    try:
                        status = main(argv)
                    except BaseException:
                        traceback.print_exc()
        finally:
            os._exit(status)
    for fd in writers:
        os.close(fd)
    with open(readers[0]) as out, open(readers[1]) as err:
        said = out.read(), err.read()
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), *said


@pytest.fixture
def read_only_history(module, monkeypatch):
    """A history of two calibrations whose backup is due, in a folder 0555 with the file 0444. The folders
    are outside pytest's (0700) temporary folder, so that the unprivileged child can reach them."""
    outer = Path(tempfile.mkdtemp(prefix="triadcal-ro-"))
    outer.chmod(0o755)
    monkeypatch.setenv("TRIADCAL_HOME", str(outer / "home"))
    folder = outer / "lab"
    folder.mkdir()
    db = folder / "history.sqlite"
    with HistoryStore(str(db), station="stand-1") as store:
        store.add(module.calibration(0))
        store.add(module.calibration(1))
    os.utime(backup_path(db), (0, 0))  # a day old: an open that may write would refresh it
    db.chmod(0o444)
    folder.chmod(0o555)
    yield db
    folder.chmod(0o755)
    shutil.rmtree(outer)


def _contents(folder: Path) -> dict[str, tuple[int, int]]:
    return {p.name: (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.iterdir()}


def test_a_read_only_history_is_read_and_nothing_is_written(read_only_history, module):
    before = _contents(read_only_history.parent)
    status, out, err = unprivileged(["history", "SN-1", "--db", str(read_only_history)])
    assert (status, err) == (0, "")
    assert "module SN-1: 2 calibration(s)" in out
    status, out, err = unprivileged(["history", "--latest", "SN-1", "--format", "firmware",
                                     "--db", str(read_only_history)])
    assert (status, err) == (0, "") and '"date_utc": "2021-06-01T12:00:00Z"' in out
    assert _contents(read_only_history.parent) == before  # no -wal, -shm or backup written


def test_storing_into_a_read_only_history_is_refused_in_one_line(read_only_history, module):
    cal = module.calibration(2).save(read_only_history.parent.parent / "cal.json")
    status, out, err = unprivileged(["history", "--add", str(cal), "--db", str(read_only_history)])
    assert status == 2 and err.count("\n") == 1, err
    assert f"{read_only_history}: read-only here (the file or its folder is not writable); nothing stored" in err
