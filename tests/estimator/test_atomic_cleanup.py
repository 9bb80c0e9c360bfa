"""A writer killed during an atomic write leaves its temporary file; the next atomic write into
that folder removes it, and never another program's file or a live writer's."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

from triadcal.estimator import atomic
from triadcal.estimator.atomic import write_text

KILLED_MID_WRITE = textwrap.dedent("""
    import os, signal, sys
    from triadcal.estimator.atomic import atomic_open
    with atomic_open(sys.argv[1]) as out:
        out.write("half of it")
        out.flush()
        os.kill(os.getpid(), signal.SIGKILL)
""")


def killed_writer_leftover(folder):
    child = subprocess.run([sys.executable, "-c", KILLED_MID_WRITE, str(folder / "result.json")], timeout=60)
    assert child.returncode == -signal.SIGKILL
    [left] = [p for p in folder.iterdir() if p.name.endswith(".tmp")]
    return left


def own_name(target: str, pid: int) -> str:
    return f".{target}.abcdefgh{atomic._own_suffix().replace(f'-{os.getpid()}.', f'-{pid}.')}"


def test_a_killed_writers_temporary_is_removed_by_the_next_write_into_its_folder(tmp_path):
    left = killed_writer_leftover(tmp_path)
    assert not (tmp_path / "result.json").exists()
    write_text(tmp_path / "other.json", "{}\n")
    assert not left.exists()
    assert sorted(os.listdir(tmp_path)) == ["other.json"]


def test_a_live_writers_another_hosts_and_another_programs_temporaries_are_kept(tmp_path):
    left = killed_writer_leftover(tmp_path)
    live = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE)
    try:
        kept = [tmp_path / own_name("live.json", live.pid), tmp_path / own_name("mine.json", os.getpid()),
                tmp_path / ".result.json.abcdefgh.tmp",                       # another program's, or ours of old
                tmp_path / f".x.json.abcdefgh.triadcal-000000-{2 ** 22 + 1}.tmp",   # another host's
                tmp_path / "notes.tmp"]
        for path in kept:
            path.write_text("someone's\n")
        write_text(tmp_path / "result.json", "{}\n")
        assert not left.exists()
        assert all(path.exists() for path in kept)
    finally:
        live.communicate(b"")
    assert live.returncode == 0


def test_only_files_of_our_naming_are_removed_never_a_folder_or_a_link(tmp_path):
    dead = killed_writer_leftover(tmp_path).name
    os.rename(tmp_path / dead, tmp_path / "target")
    (tmp_path / dead).symlink_to(tmp_path / "target")
    folder = tmp_path / dead.replace("result", "folder")
    folder.mkdir()
    write_text(tmp_path / "x.json", "{}\n")
    assert (tmp_path / dead).is_symlink() and (tmp_path / "target").exists() and folder.is_dir()
