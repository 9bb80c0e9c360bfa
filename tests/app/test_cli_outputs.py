"""Never onto an input, never a traceback for an unwritable output, validated before any write."""
from __future__ import annotations

import errno
import os

import pytest

from triadcal.app.cli import main
from triadcal.estimator.runfile import read_run


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("static12")
    assert main(["simulate", "--preset", "static-12", "--seed", "3", "--out", str(out)]) == 0
    assert main(["calibrate", str(out / "run.csv"), "--method", "static", "-o", str(out / "static.json")]) == 0
    return out


def snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def one_line_error(capsys, *parts):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for part in parts:
        assert part in err, err
    return err


@pytest.mark.parametrize("target", ["run.json", "run.csv"])
def test_calibrate_refuses_to_write_onto_its_run(session, capsys, target):
    before = snapshot(session)
    assert main(["calibrate", str(session / "run.csv"), "--method", "static", "-o", str(session / target)]) == 2
    one_line_error(capsys, target, "is one of the inputs")
    assert snapshot(session) == before


@pytest.mark.parametrize("flag", ["-o", "--track"])
@pytest.mark.parametrize("where, reason", [
    (lambda d: d, "is a directory"),
    (lambda d: d / "run.csv" / "r.json", "is not a directory"),
    (lambda d: "/proc/r.json", "cannot write in /proc"),
])
def test_calibrate_names_an_unwritable_output_before_computing(session, capsys, monkeypatch, flag, where, reason):
    import triadcal.app.commands.calibrate as calibrate
    import triadcal.estimator.checked_blocks as checked_blocks
    for module, reader in ((calibrate, "read_run"), (checked_blocks, "read_run_blocks")):
        monkeypatch.setattr(module, reader, lambda *_: pytest.fail("read the run before checking the output"))
    args = ["calibrate", str(session / "run.csv"), "--method", "dynamic", flag, str(where(session))]
    assert main(args) == 2
    one_line_error(capsys, flag, reason)


def test_import_refuses_to_write_onto_its_source(tmp_path, capsys):
    source = tmp_path / "log.csv"
    source.write_text("t,x,y,z\n0,1500,1500,1674\n0.01,1500,1500,1674\n")
    for target in (source, tmp_path / "log.json"):
        source_json = tmp_path / "log.json"
        if target == source_json:
            source_json.write_text("{}")
            assert main(["import", str(tmp_path / "other.txt"), "--columns", "t_s,wx,wy,wz", "--unit", "mV",
                         "-o", str(source)]) == 2
        else:
            assert main(["import", str(source), "--columns", "t_s,wx,wy,wz", "--unit", "mV", "-o", str(target)]) == 2
        one_line_error(capsys, "is one of the inputs" if target == source else "no such file")
    assert source.read_text().startswith("t,x,y,z")


@pytest.mark.parametrize("target, reason", [("{d}", "is a directory"), ("/proc/run.csv", "cannot write in /proc"),
                                            ("{d}/log.csv/run.csv", "is not a directory")])
def test_import_names_an_unwritable_output(tmp_path, capsys, target, reason):
    source = tmp_path / "log.csv"
    source.write_text("0,1500,1500,1674\n0.01,1500,1500,1674\n")
    assert main(["import", str(source), "--columns", "t_s,wx,wy,wz", "--unit", "mV",
                 "-o", target.format(d=tmp_path)]) == 2
    one_line_error(capsys, "-o", reason)


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "rec"
    assert main(["record", "--instant", "--trajectory", "static-6", "--dwell-s", "2", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("name", ["outputs.f64", "angles.f64", "meta.csv", "header.csv"])
def test_recording_export_refuses_the_recordings_own_files(recording, capsys, name):
    before = snapshot(recording)
    assert main(["recording", str(recording), "--export", str(recording / name)]) == 2
    one_line_error(capsys, "--export", "is one of the inputs")
    assert snapshot(recording) == before


def test_recording_export_names_an_unwritable_output(recording, capsys):
    assert main(["recording", str(recording), "--export", str(recording)]) == 2
    one_line_error(capsys, "--export", "is a directory")
    assert main(["recording", str(recording), "--export", str(recording / "run.csv")]) == 0
    assert read_run(recording / "run.csv").samples > 0


def test_report_validates_everything_before_writing(session, tmp_path, capsys):
    out = tmp_path / "out"
    base = ["report", str(session / "run.csv"), "--results", str(session / "static.json"), "--serial", "SN-1",
            "-o", str(out / "report.pdf"), "--calibration-file", str(out / "cal.json")]
    assert main([*base, "--calibrate-with", "dynamic", "--db", str(tmp_path / "h.db")]) == 2
    one_line_error(capsys, "--calibrate-with dynamic")
    assert main([*base[:-4], "-o", str(session / "static.json")]) == 2
    one_line_error(capsys, "-o", "is one of the inputs")
    assert main([*base[:-4], "-o", "/proc/report.pdf"]) == 2
    one_line_error(capsys, "-o", "cannot write in /proc")
    assert not out.exists() or os.listdir(out) == []


@pytest.mark.parametrize("command", [
    lambda d, out: ["calibrate", str(d["session"] / "run.csv"), "--method", "static", "-o", str(out)],
    lambda d, out: ["import", str(d["session"] / "run.csv"), "--columns", "t_s,_,_,wx,wy,wz", "--unit", "mV",
                    "-o", str(out)],
    lambda d, out: ["recording", str(d["recording"]), "--export", str(out)],
], ids=["calibrate", "import", "recording --export"])
def test_a_full_disk_is_one_line_and_leaves_no_file(session, recording, tmp_path, capsys, monkeypatch, command):
    out = tmp_path / "full" / "out.csv"
    out.parent.mkdir()
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))))
    assert main(command({"session": session, "recording": recording}, out)) == 2
    one_line_error(capsys, "out.csv: not written (No space left on device)")
    assert os.listdir(out.parent) == []
