"""What a newcomer needs from the README (issue 12): each point is checked against the code it names."""
from pathlib import Path

from triadcal.app.cli import build_parser
from triadcal.estimator.simulate import PRESETS

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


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
