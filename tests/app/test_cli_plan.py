"""`triadcal plan`: the bound table, observability, time to a target, the optimised trajectory."""
import argparse
import json
import re

import pytest

from triadcal.app.cli import build_parser, main
from triadcal.estimator.crlb import cramer_rao
from triadcal.estimator.model import DEG
from triadcal.estimator.simulate import preset
from triadcal.estimator.trajectory_file import load_trajectory
from triadcal.plugins.api import StandLimits


def _row(out: str, name: str) -> list[str]:
    line = next(row for row in out.splitlines() if row.split() and row.split()[0] == name)
    return line.split()


def test_plan_prints_the_bound_of_every_parameter_of_the_seed_law(capsys):
    assert main(["plan"]) == 0
    out = capsys.readouterr().out
    bound = cramer_rao(preset("table4-exp1", None))
    assert "peak rate 75.4 deg/s" in out and "100000 samples" in out
    for name in bound.names:
        assert float(_row(out, name)[1]) == pytest.approx(bound.sigma[name], rel=1e-3), name
    assert _row(out, "W0_x")[3:] == [f"{bound.deviation_sigma('W0_x'):.4g}", "mg"]
    assert _row(out, "K_z")[4] == "%"
    assert "every parameter is observable" in out


def test_plan_without_the_level_reading_names_what_it_cannot_observe(capsys):
    assert main(["plan", "--no-level-check", "--rate-hz", "100", "--oscillation-s", "40"]) == 0
    out = capsys.readouterr().out
    assert "not observable with this plan: gamma_y, gamma_z, delta_lambda2" in out
    assert _row(out, "delta_lambda2")[1:] == ["not", "observable"]


def test_plan_target_says_how_long_to_oscillate(capsys):
    assert main(["plan", "--target", "W0=0.6mg,angles=4arcmin,dR=3.5mm", "--confidence", "3"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"oscillate ([0-9.]+) s .*binding: (\w+)", out)
    assert m and 40.0 < float(m.group(1)) < 60.0 and m.group(2) == "dR_x"


def test_plan_target_out_of_reach_says_so(capsys):
    assert main(["plan", "--target", "K=0.012%", "--confidence", "3", "--rate-hz", "100"]) == 0
    assert "not reached within 90 s of oscillation" in capsys.readouterr().out


def test_plan_optimise_writes_a_runnable_trajectory_within_the_limits(tmp_path, capsys):
    out = tmp_path / "short.json"
    assert main(["plan", "--optimise", "--require", "W0=0.6mg,angles=4arcmin,dR=3.5mm", "--confidence", "3",
                 "--peak-rate-deg-s", "70", "--peak-acc-deg-s2", "30", "--lambda2-range-deg", "-120", "120",
                 "--max-oscillation-s", "60", "--iterations", "4", "--population", "4", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "binding requirement:" in text and "seed's law" in text and f"wrote {out}" in text
    law = load_trajectory(out)
    assert StandLimits(70 * DEG, 30 * DEG, None, (-120 * DEG, 120 * DEG)).violations(law) == []
    doc = json.loads(out.read_text())
    assert doc["design"]["coverage_k"] == 3.0 and doc["design"]["met"] is True
    assert set(doc["predicted_sigma"]) >= {"W0_x", "dR_z", "alpha_x"}


def test_plan_reads_a_built_in_trajectory_by_name(capsys):
    assert main(["plan", "--trajectory", "shortest-table2-3sigma", "--rate-hz", "100"]) == 0
    assert "harmonic law: A1" in capsys.readouterr().out


@pytest.mark.parametrize("argv, fragment", [
    (["plan", "--target", "W0=0.6parsec"], "unknown unit 'parsec'"),
    (["plan", "--optimise"], "--optimise needs --require"),
    (["plan", "--trajectory", "/nonexistent/p.json"], "no such file"),
    (["plan", "--positions", "6", "--target", "W0=1mg"], "applies to a harmonic law"),
])
def test_bad_plan_input_is_one_line_and_exit_2(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1


def test_a_bad_target_is_refused_before_anything_is_printed(capsys):
    assert main(["plan", "--target", "table2"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # not the bound table first
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and "--target" in err and "'table2'" in err
    for accepted in ("NAME=VALUEUNIT", "W0", "angles", "dR", "mg", "arcmin", "mm", "e.g. W0=0.6mg"):
        assert accepted in err, accepted


def _every_parser(parser, name="triadcal"):
    """(name, parser) of the command line and of every sub-command, nested ones too."""
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _every_parser(sub, f"{name} {sub_name}")


def test_help_speaks_to_the_user_not_of_the_tracker():
    helps = dict((name, parser.format_help()) for name, parser in _every_parser(build_parser()))
    assert {"triadcal plan", "triadcal study levelling"} <= set(helps)
    tracker = [name for name, text in helps.items() if re.search(r"\bissues?\b", text, re.IGNORECASE)]
    assert tracker == []
    assert "the shortest test for a required accuracy" in helps["triadcal plan"]
