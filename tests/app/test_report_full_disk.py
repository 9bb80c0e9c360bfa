"""A report or figure on a nearly full disk: one line with what is free, and no partial file.

A real full file system needs root (a small tmpfs or loop mount), so the disk fills at the writer:
the temporary file atomic_open opens takes 4 KB and then fails as a full disk does, and
matplotlib's backends meet it as they would (the PDF backend ends in a zlib error).
"""
import errno
import os
import re
from dataclasses import replace

import numpy as np
import pytest
from matplotlib.figure import Figure

import triadcal.estimator.atomic as atomic
from triadcal.app.cli import main
from triadcal.app.report.document import save_pdf
from triadcal.app.report.study_figure import save_study_figure
from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.study import GROUPS, STUDIED, GroupFigures, StudyPoint, StudyRow
from triadcal.estimator.trajectory import StaticPlan

FULL = r"cannot write {}: no space left on the device \(free \d+ MB\)$"


class FillingFile:
    """A file that takes `room` bytes, then fails each write with ENOSPC."""

    def __init__(self, file, room: int):
        self.file, self.room = file, room

    def write(self, data) -> int:
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.room -= len(data)
        return self.file.write(data)

    def __getattr__(self, name):
        return getattr(self.file, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self.file.__exit__(*exc)


@pytest.fixture
def nearly_full_disk(monkeypatch):
    real = os.fdopen
    monkeypatch.setattr(atomic.os, "fdopen", lambda fd, mode, **kw: FillingFile(real(fd, mode, **kw), 4096))


@pytest.fixture(scope="module")
def static_session():
    rng = np.random.default_rng(21)
    return simulate(with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(12, dwell_s=5.0)), rng)


def test_report_on_a_full_disk_is_one_line_and_leaves_the_old_report(tmp_path, static_session, capsys, request):
    write_run(tmp_path / "run.csv", static_session.run)
    replace(static_session.truth, method="static").save(tmp_path / "static.json")
    out = tmp_path / "reports" / "r.pdf"
    out.parent.mkdir()
    out.write_bytes(b"the report of yesterday")
    request.getfixturevalue("nearly_full_disk")
    assert main(["report", str(tmp_path / "run.csv"), "--results", str(tmp_path / "static.json"),
                 "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "zlib" not in err
    assert re.search(FULL.format(out), err.strip())
    assert sorted(p.name for p in out.parent.iterdir()) == ["r.pdf"]
    assert out.read_bytes() == b"the report of yesterday"


def test_study_figure_on_a_full_disk_is_the_same_line(tmp_path, nearly_full_disk):
    figures = {g: GroupFigures(1.0, 1.2) for g in GROUPS}
    rows = [StudyRow(StudyPoint(m, level, 60.0), 3, figures, 0.9) for m in STUDIED for level in (1.0, 2.0)]
    out = tmp_path / "s.png"
    with pytest.raises(atomic.WriteError, match=FULL.format(out)):
        save_study_figure(out, rows, "levelling", "a study")
    assert list(tmp_path.iterdir()) == []


def test_another_reason_is_named_as_it_is(tmp_path, monkeypatch):
    def refuse(fd, mode, **kw):
        os.close(fd)
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
    monkeypatch.setattr(atomic.os, "fdopen", refuse)
    with pytest.raises(atomic.WriteError, match=rf"cannot write {tmp_path / 'r.pdf'}: permission denied$"):
        save_pdf([Figure()], tmp_path / "r.pdf", "t", "c")
    assert list(tmp_path.iterdir()) == []
