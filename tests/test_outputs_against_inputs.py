"""Every command's outputs are checked against all its inputs and against each other before any work.

A walk over every sub-command's parser finds each option that names a file or folder; each must be
classified below as an input or an output, and each output must have a case here that points it at
one of the command's inputs (or at another output) and is refused in one line naming both options,
the input untouched. A new command with an output cannot forget the check without failing this test.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
from pathlib import Path

import pytest

from triadcal.app.cli import build_parser, main
from triadcal.resources import resource_dir

IN, OUT = "input", "output"
# Every option of a sub-command that names a file or a folder: (command, dest) -> what it is.
PATH_OPTIONS = {
    ("simulate", "out"): OUT, ("simulate", "fixture"): IN, ("simulate", "truth"): IN,
    ("import", "file"): IN, ("import", "output"): OUT,
    ("calibrate", "run_csv"): IN, ("calibrate", "output"): OUT, ("calibrate", "levelling_from"): IN,
    ("calibrate", "track"): OUT, ("calibrate", "gyro_output"): OUT,
    ("compare", "results"): IN, ("compare", "truth"): IN,
    ("plan", "fixture"): IN, ("plan", "trajectory"): IN, ("plan", "out"): OUT,
    ("apply", "calibration"): IN, ("apply", "run"): IN, ("apply", "out"): OUT, ("apply", "gyro"): IN,
    ("report", "run"): IN, ("report", "results"): IN, ("report", "track"): IN, ("report", "db"): IN,
    ("report", "out"): OUT, ("report", "calibration_file"): OUT,
    ("history", "db"): IN, ("history", "add"): IN, ("history", "plot"): OUT,
    ("record", "out"): OUT, ("record", "export"): OUT,
    ("recording", "directory"): IN, ("recording", "export"): OUT,
    ("study levelling", "out"): OUT, ("study duration", "out"): OUT, ("study zeros", "out"): OUT,
    ("run", "profile"): IN, ("run", "fixture"): IN, ("run", "out"): OUT,
    ("gui", "profile"): IN,
    # The symlinks to the emulator's ptys: links made for a client to open, no file the program writes.
    ("emulate", "pty_link"): "link",
}
NAMES_A_FILE = re.compile(r"PATH|DIR|FILE|CSV|\.(json|csv|png|pdf)$")


def sub_commands(parser: argparse.ArgumentParser, prefix: str = ""):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from sub_commands(sub, f"{prefix} {name}".strip())
    if prefix:
        yield prefix, parser


def names_a_path(action: argparse.Action) -> bool:
    """A Path, a file-like metavar, or text that may name a JSON file (a profile, a trajectory)."""
    return (action.type is Path or (isinstance(action.metavar, str) and bool(NAMES_A_FILE.search(action.metavar)))
            or bool(re.search(r"\bJSON file\b|\ba \w+ JSON\b|\bJSON \(format", action.help or "")))


def path_options() -> set[tuple[str, str]]:
    return {(command, action.dest) for command, parser in sub_commands(build_parser())
            for action in parser._actions if names_a_path(action)}


def test_every_option_that_names_a_file_is_classified():
    found = path_options()
    assert found - PATH_OPTIONS.keys() == set(), "classify these options as input or output"
    assert PATH_OPTIONS.keys() - found == set(), "these options are gone: drop them from PATH_OPTIONS"


def test_every_output_has_a_refusal_case():
    outputs = {key for key, kind in PATH_OPTIONS.items() if kind == OUT}
    assert outputs == {key for case in CASES for key in case[0]}


# ---- the files the cases point outputs at


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("outputs")
    static, dynamic = d / "static", d / "dynamic"
    assert main(["simulate", "--preset", "static-12", "--seed", "3", "--dwell-s", "5", "--rate-hz", "100",
                 "--out", str(static)]) == 0
    assert main(["simulate", "--seed", "1", "--rate-hz", "100", "--oscillation-s", "20", "--out", str(dynamic)]) == 0
    assert main(["calibrate", str(static / "run.csv"), "--method", "static", "-o", str(d / "static.json")]) == 0
    assert main(["calibrate", str(dynamic / "run.csv"), "--method", "dynamic", "-o", str(d / "D.json")]) == 0
    assert main(["report", str(static / "run.csv"), "--results", str(d / "static.json"), "--serial", "SN-1",
                 "-o", str(d / "r.pdf"), "--calibration-file", str(d / "CAL.json"), "--db", str(d / "h.sqlite")]) == 0
    shutil.copy(d / "h.sqlite", d / "h.png")
    shutil.copy(resource_dir() / "fixtures" / "example-8.json", d / "fixture.json")
    shutil.copytree(static, d / "sim")   # a run and its truth, simulated again onto itself
    (d / "plain-file").write_text("a file, not a folder\n")
    recording = d / "rec"
    assert main(["record", "--instant", "--trajectory", "static-6", "--dwell-s", "2", "--out", str(recording)]) == 0
    return d


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# (the options a case covers, argv with {d} for the files' folder, what the one line must name)
CASES = [
    ({("apply", "out")}, "apply {d}/CAL.json {d}/static/run.csv -o {d}/CAL.json", ["-o", "is one of the inputs",
                                                                                  "CAL.json"]),
    ({("calibrate", "output")}, "calibrate {d}/static/run.csv --method static --levelling-from {d}/D.json "
                                "-o {d}/D.json", ["-o", "--levelling-from", "is one of the inputs"]),
    ({("calibrate", "gyro_output")}, "calibrate {d}/static/run.csv --triad gyro --gyro-output {d}/static/run.json",
     ["--gyro-output", "is one of the inputs"]),
    ({("calibrate", "track")}, "calibrate {d}/dynamic/run.csv --method dynamic -o {d}/static.json "
                               "--track {d}/static.json", ["--track", "-o", "is also the output"]),
    ({("import", "output")}, "import {d}/static.json --columns t_s,wx,wy,wz --unit mV -o {d}/static.csv",
     ["-o", "FILE", "static.json", "is one of the inputs"]),
    ({("simulate", "out")}, "simulate --preset static-12 --dwell-s 5 --rate-hz 100 --truth {d}/sim/truth.json "
                            "--out {d}/sim --overwrite", ["--out", "--truth", "is one of the inputs"]),
    ({("plan", "out")}, "plan --optimise --require W0=1mg --fixture {d}/fixture.json --out {d}/fixture.json",
     ["--out", "--fixture", "is one of the inputs"]),
    ({("report", "out")}, "report {d}/static/run.csv --results {d}/static.json --serial SN-1 -o {d}/h.sqlite "
                          "--calibration-file {d}/c2.json --db {d}/h.sqlite", ["-o", "--db", "is one of the inputs"]),
    ({("report", "calibration_file")}, "report {d}/static/run.csv --results {d}/static.json --serial SN-1 "
                                       "-o {d}/r2.pdf --calibration-file {d}/static/run.json --no-history",
     ["--calibration-file", "RUN.csv's sidecar", "is one of the inputs"]),
    ({("history", "plot")}, "history SN-1 --db {d}/h.png --plot {d}/h.png", ["--plot", "--db", "is one of the inputs"]),
    ({("record", "out"), ("record", "export")}, "record --instant --trajectory static-6 --dwell-s 2 --out {d}/R "
                                                "--export {d}/R", ["--export", "--out", "is also the output"]),
    ({("recording", "export")}, "recording {d}/rec --export {d}/rec/outputs.f64",
     ["--export", "outputs.f64", "is one of the inputs"]),
    ({("study levelling", "out")}, "study levelling --seeds 1 --processes 1 --rate-hz 50 --out {d}/plain-file",
     ["--out", "is a file, not a folder"]),
    ({("study duration", "out")}, "study duration --seeds 1 --processes 1 --rate-hz 50 --out {d}/none/deeper",
     ["--out", "does not exist; create it first"]),
    ({("study zeros", "out")}, "study zeros --seeds 1 --processes 1 --rate-hz 50 --out {d}/plain-file",
     ["--out", "is a file, not a folder"]),
    ({("run", "out")}, "run --serial SN-1 --instant --fixture {d}/fixture.json --out {d}/fixture.json",
     ["--out", "--fixture", "is one of the inputs"]),
]


@pytest.mark.parametrize("covers, argv, named", CASES, ids=[" ".join(sorted(" ".join(k) for k in c[0])) for c in CASES])
def test_an_output_onto_an_input_or_another_output_is_refused_before_any_work(files, capsys, covers, argv, named):
    before = snapshot(files)
    assert main(argv.format(d=files).split()) == 2
    err = one_line(capsys)
    for part in named:
        assert part in err, err
    assert snapshot(files) == before
    assert not (files / "R").exists() and not (files / "none").exists()


def test_an_output_that_is_an_input_by_a_link_is_refused(files, tmp_path, capsys):
    (tmp_path / "hard.json").hardlink_to(files / "D.json")
    (tmp_path / "soft.json").symlink_to(files / "D.json")
    before = (files / "D.json").read_bytes()
    for link in ("hard.json", "soft.json"):
        assert main(["calibrate", str(files / "static" / "run.csv"), "--method", "static",
                     "--levelling-from", str(files / "D.json"), "-o", str(tmp_path / link)]) == 2
        assert "is one of the inputs (--levelling-from" in one_line(capsys)
    assert (files / "D.json").read_bytes() == before


def test_apply_refuses_the_runs_sidecar_as_its_output(files, capsys):
    before = snapshot(files)
    assert main(["apply", str(files / "CAL.json"), str(files / "static" / "run.csv"),
                 "-o", str(files / "static" / "run.json")]) == 2
    assert "is one of the inputs (RUN.csv's sidecar" in one_line(capsys)
    assert snapshot(files) == before


def test_a_sessions_result_onto_its_levelling_source_is_refused(tmp_path, capsys):
    session, out = tmp_path / "session", tmp_path / "out"
    assert main(["simulate", "--modules", "2", "--rate-hz", "20", "--oscillation-s", "10", "--out", str(session)]) == 0
    out.mkdir()
    source = out / "SN-1.json"
    source.write_text("{}\n")
    assert main(["calibrate", str(session), "--method", "static", "--levelling-from", str(source),
                 "-o", str(out)]) == 2
    assert "-o " in (err := one_line(capsys)) and "--levelling-from" in err
    assert source.read_text() == "{}\n"


@pytest.mark.parametrize("argv, folder", [
    ("calibrate {d}/static/run.csv --method static -o {d}/new/result.json", "new"),
    ("simulate --rate-hz 100 --out {d}/new/deeper", "new"),
    ("history --add {d}/CAL.json --db {d}/new/h.sqlite", "new"),
    ("history SN-1 --db {d}/h.sqlite --plot {d}/new/drift.png", "new"),
    ("recording {d}/rec --export {d}/new/run.csv", "new"),
    ("apply {d}/CAL.json {d}/static/run.csv -o {d}/new/f.csv", "new"),
])
def test_an_output_in_a_missing_folder_is_refused_alike_for_every_option(files, capsys, argv, folder):
    """One rule for -o, --out, --db, --plot and --export: the folder an output goes in must exist
    (an output folder itself, like simulate's --out, is made, inside an existing one)."""
    assert main(argv.format(d=files).split()) == 2
    assert f"{folder} does not exist" in one_line(capsys)
    assert not (files / folder).exists()


def test_an_output_folder_is_made_inside_an_existing_one(files, tmp_path):
    assert main(["simulate", "--rate-hz", "50", "--oscillation-s", "5", "--out", str(tmp_path / "made")]) == 0
    assert sorted(os.listdir(tmp_path / "made")) == ["run.csv", "run.json", "truth.json"]
