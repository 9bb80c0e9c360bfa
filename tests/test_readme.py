"""What a newcomer needs from the README (issue 12): each point is checked against the code it names."""
import argparse
import re
from pathlib import Path

from triadcal.app.cli import build_parser
from triadcal.estimator.simulate import PRESETS

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")


def test_the_readme_lists_every_simulate_preset():
    line = next(row for row in README.splitlines() if row.startswith("| `triadcal simulate --preset"))
    assert all(name in line for name in PRESETS)


def test_the_readme_runs_the_tests_and_the_gui_as_they_run_on_a_headless_machine():
    assert ".venv/bin/python -m pytest tests/e2e" in README and "`pytest tests/e2e`" not in README
    assert "xvfb-run -a .venv/bin/triadcal gui" in README


def test_the_readme_says_how_a_calibration_file_is_made_and_how_drivers_reach_an_emulator():
    apply_row = next(row for row in README.splitlines() if row.startswith("| `triadcal apply"))
    assert "--calibration-file CAL.json" in apply_row
    report = build_parser().parse_args(["report", "run.csv", "--results", "r.json", "-o", "r.pdf",
                                        "--serial", "SN", "--calibration-file", "CAL.json"])
    assert str(report.calibration_file) == "CAL.json"
    emulate = next(line for line in README.splitlines() if line.startswith(".venv/bin/triadcal emulate"))
    record = next(line for line in README.splitlines() if line.startswith(".venv/bin/triadcal record"))
    links = emulate.split("--pty-link ")[1].split(" &")[0].split()
    parsed = build_parser().parse_args(emulate.split()[1:-1])
    assert parsed.pty_link == links
    assert f"--stand-set url={links[0]}" in record and "--module-set url=" in README


def test_every_speed_and_accuracy_figure_names_its_day_and_a_command_that_exists():
    section = README.split("## Accuracy and speed")[1].split("\n## ")[0]
    lines = section.splitlines()
    header = lines.index("| figure | measured | target | measured on, command |")
    rows = [line for line in lines[header + 2:] if line.startswith("| ")]
    assert len(rows) > 10
    subcommands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices
    paragraphs = [p for p in "\n".join(lines[:header]).split("\n\n") if "command:" in p and not p.startswith("|")]
    assert paragraphs  # the accuracy table's measurement is told above it
    sources = [(p, re.findall(r"command:\s*`([^`]+)`", p)) for p in paragraphs]
    sources += [(row, re.findall(r"`([^`]+)`", row.strip(" |").rsplit("|", 1)[1])) for row in rows]
    for text, commands in sources:
        assert commands, f"no command: {text}"
        for words in map(str.split, commands):
            if words[0] == "pytest":
                assert (ROOT / words[1]).is_file(), words
            elif words[0].endswith(".py"):
                script = (ROOT / "benchmarks" / Path(words[0]).name).read_text()
                assert all(f'"{flag}"' in script for flag in words[1:] if flag.startswith("--")), words
            else:
                assert words[0] == "triadcal" and words[1] in subcommands, words
        # A test asserts its target on every run; a measurement holds for the day it was made.
        assert DATE.search(text) or all(c.startswith("pytest ") for c in commands), text
