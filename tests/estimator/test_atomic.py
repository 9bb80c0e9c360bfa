"""Atomic writes: a full disk or a crash leaves the old file or none, never a truncated one."""
from __future__ import annotations

import errno
import json
import os

import numpy as np
import pytest

from triadcal.estimator.atomic import WriteError, atomic_open, check_writable, write_text
from triadcal.estimator.jsonfile import write_json
from triadcal.estimator.runfile import RunData, RunMeta, read_run, write_run


@pytest.fixture
def full_disk(monkeypatch):
    """The disk fills up at the final flush: what a real ENOSPC does to a file being written."""
    def no_space(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(os, "fsync", no_space)


def small_run(n=50, value=1500.0):
    t = np.arange(n) / 100.0
    return RunData(t, np.zeros((n, 2)), np.full((n, 3), value), RunMeta())


def test_a_full_disk_leaves_the_old_file_and_no_temporary_one(tmp_path, full_disk):
    target = tmp_path / "result.json"
    target.write_text("old\n")
    with pytest.raises(WriteError, match=r"result\.json: not written \(No space left on device\)"):
        write_text(target, "new\n")
    assert target.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["result.json"]


def test_a_full_disk_leaves_no_file_when_there_was_none(tmp_path, full_disk):
    with pytest.raises(WriteError, match="No space left on device"):
        write_run(tmp_path / "run.csv", small_run())
    assert os.listdir(tmp_path) == []


def test_a_full_disk_never_leaves_a_truncated_run(tmp_path, monkeypatch):
    write_run(tmp_path / "run.csv", small_run(value=1500.0))
    before = (tmp_path / "run.csv").read_bytes()
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left")))
    with pytest.raises(WriteError):
        write_run(tmp_path / "run.csv", small_run(n=5000, value=1600.0))
    assert (tmp_path / "run.csv").read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["run.csv", "run.json"]


def test_an_error_inside_the_block_removes_the_temporary_file(tmp_path):
    with pytest.raises(RuntimeError), atomic_open(tmp_path / "x.csv") as out:
        out.write("half a row,")
        raise RuntimeError("the writer failed")
    assert os.listdir(tmp_path) == []


def test_a_written_file_gets_the_usual_permissions(tmp_path):
    write_text(tmp_path / "a.txt", "x")
    (tmp_path / "b.txt").write_text("x")
    assert os.stat(tmp_path / "a.txt").st_mode == os.stat(tmp_path / "b.txt").st_mode


def test_write_json_refuses_a_non_finite_value_naming_its_key(tmp_path):
    with pytest.raises(WriteError, match=r"key 'sigma\.K_mV_per_g\[2\]' \(nan\) is not a finite number"):
        write_json(tmp_path / "r.json", {"format": "x", "sigma": {"K_mV_per_g": [1.0, 2.0, float("nan")]}})
    assert not (tmp_path / "r.json").exists()
    write_json(tmp_path / "r.json", {"a": [1.0, None]})
    assert json.loads((tmp_path / "r.json").read_text()) == {"a": [1.0, None]}


def test_write_run_refuses_a_non_finite_cell_naming_row_and_column(tmp_path):
    run = small_run()
    run.outputs[7, 1] = np.inf
    with pytest.raises(WriteError, match=r"row 9, column wy_mV is inf"):
        write_run(tmp_path / "run.csv", run)
    assert os.listdir(tmp_path) == []


def test_write_run_round_trips(tmp_path):
    write_run(tmp_path / "run.csv", small_run())
    assert read_run(tmp_path / "run.csv").samples == 50


@pytest.mark.parametrize("make, message", [
    (lambda d: d, "is a directory"),
    (lambda d: (d / "file.txt").write_text("x") and d / "file.txt" / "out.json", "is not a directory"),
    (lambda d: "/proc/triadcal-out.json", "cannot write in /proc"),
])
def test_check_writable_names_an_unwritable_path(tmp_path, make, message):
    with pytest.raises(WriteError, match=message):
        check_writable(make(tmp_path), what="-o")


def test_check_writable_refuses_an_input_and_leaves_nothing_behind(tmp_path):
    source = tmp_path / "run.csv"
    source.write_text("data")
    with pytest.raises(WriteError, match=r"-o .*run\.csv: is one of the inputs"):
        check_writable(tmp_path / "." / "run.csv", inputs=[source], what="-o")
    assert check_writable(tmp_path / "out.json", inputs=[source]) == tmp_path / "out.json"
    with pytest.raises(WriteError, match=r"the folder .*new does not exist; create it first"):
        check_writable(tmp_path / "new" / "out.json", inputs=[source])
    assert os.listdir(tmp_path) == ["run.csv"]
