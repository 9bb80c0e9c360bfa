"""The long commands' progress bar: on stderr when it is a terminal, nothing when it is piped,
and the commands' output the same either way."""
import io
import re
import sys

import pytest

from triadcal.app.cli import main
from triadcal.estimator.runfile import read_run

OPTIMISE = ["plan", "--optimise", "--require", "W0=0.6mg,angles=4arcmin,dR=3.5mm", "--iterations", "2",
            "--population", "4", "--max-oscillation-s", "30"]
SHORT_RUN = ["--rate-hz", "100", "--still-s", "2", "--oscillation-s", "12"]


class Terminal(io.StringIO):
    """stderr as a terminal: what tqdm asks before it draws."""

    def isatty(self):
        return True


def run_on(terminal: bool, argv, capsys, monkeypatch):
    """(stdout, stderr) of the command, with stderr a terminal or a pipe."""
    capsys.readouterr()
    tty = Terminal()
    if terminal:
        monkeypatch.setattr(sys, "stderr", tty)
    assert main(argv) == 0
    captured = capsys.readouterr()
    monkeypatch.undo()
    return captured.out, tty.getvalue() if terminal else captured.err


def without_timing(text: str) -> str:
    return re.sub(r"\(search [0-9.]+ s\)", "(search s)", text)


def test_plan_optimise_draws_its_bar_on_a_terminal_only(capsys, monkeypatch):
    piped_out, piped_err = run_on(False, OPTIMISE, capsys, monkeypatch)
    assert piped_err == "" and piped_out.startswith("requirement W0=0.6mg")
    out, err = run_on(True, OPTIMISE, capsys, monkeypatch)
    # each family (6, 10, 9 variables) x population 4: 2 generations within the limits, 1 relaxed; the final bound
    steps = sum(4 * n * (2 + 1) + 4 * n * (1 + 1) for n in (6, 10, 9)) + 1
    assert re.search(rf"searching the shortest plan: .*\b\d+/{steps}\b", err)
    assert without_timing(out) == without_timing(piped_out)  # the bar is on stderr alone


def test_calibrate_dynamic_counts_both_passes_over_the_file(tmp_path, capsys, monkeypatch):
    assert main(["simulate", "--out", str(tmp_path / "run"), *SHORT_RUN]) == 0
    path = tmp_path / "run" / "run.csv"
    argv = ["calibrate", str(path), "--method", "dynamic"]
    piped_out, piped_err = run_on(False, argv, capsys, monkeypatch)
    assert piped_err == ""
    out, err = run_on(True, argv, capsys, monkeypatch)
    samples = len(read_run(path).t)
    assert re.search(rf"dynamic method on run.csv: .*\b\d+/{2 * samples}\b", err)  # live pass and refinement
    assert out == piped_out


@pytest.mark.parametrize("method", ["dynamic", "static"])
def test_a_session_folder_counts_its_modules(tmp_path, capsys, monkeypatch, method):
    layout = SHORT_RUN if method == "dynamic" else ["--rate-hz", "50", "--positions", "6", "--dwell-s", "10"]
    assert main(["simulate", "--modules", "2", "--out", str(tmp_path / "session"), *layout]) == 0
    argv = ["calibrate", str(tmp_path / "session"), "--method", method]
    piped_out, piped_err = run_on(False, argv, capsys, monkeypatch)
    assert "%|" not in piped_err  # dynamic: each module's line, no bar
    out, err = run_on(True, argv, capsys, monkeypatch)
    assert re.search(rf"{method} method on 2 modules: .*\b[0-2]/2\b", err)
    assert out == piped_out


def test_a_study_counts_its_sessions(tmp_path, capsys, monkeypatch):
    argv = ["study", "levelling", "--seeds", "1", "--rate-hz", "50", "--levelling-arcmin", "0",
            "--oscillation-s", "10", "--dwell-s", "4", "--processes", "1"]
    piped_out, piped_err = run_on(False, [*argv, "--out", str(tmp_path / "piped")], capsys, monkeypatch)
    assert piped_err == ""
    out, err = run_on(True, [*argv, "--out", str(tmp_path / "terminal")], capsys, monkeypatch)
    assert re.search(r"levelling study: .*\b[0-2]/2\b", err)  # a static and a dynamic session
    assert out.splitlines()[:-1] == piped_out.splitlines()[:-1]  # the last line names the folder and the time
