"""simulate --modules, calibrate on a session folder and plan --modules, from the command line."""
import json

import pytest

from triadcal.app.cli import main
from triadcal.estimator.multi.fixture_file import read_fixture
from triadcal.estimator.multi.session import read_session
from triadcal.estimator.multi.stand_result import StandResult
from triadcal.estimator.results import CalibrationResult
from triadcal.resources import resource_dir

SHORT = ["--rate-hz", "100", "--still-s", "2", "--oscillation-s", "12"]


@pytest.fixture(scope="module")
def dynamic_session(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli") / "session"
    assert main(["simulate", "--modules", "2", "--seed", "4", "--out", str(folder), *SHORT]) == 0
    return folder


def test_dynamic_session_writes_one_result_per_module_and_the_stand(dynamic_session, tmp_path, capsys):
    out = tmp_path / "results"
    assert main(["calibrate", str(dynamic_session), "--method", "dynamic", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    printed = captured.out
    assert "== module SN-1" in printed and "== module SN-2" in printed
    # A line on stderr as each module's filter ends, in whichever order they end.
    progress = sorted(line for line in captured.err.splitlines() if "filtered" in line)
    assert [line.split(":")[0] for line in progress] == ["SN-1", "SN-2"]
    assert any(line.endswith("(2 of 2 modules)") for line in progress)
    assert "stand errors (arcmin), fused from 2 modules" in printed
    stand = StandResult.load(out / "stand.json")
    assert stand.modules == ("SN-1", "SN-2") and set(stand.alone) == {"SN-1", "SN-2"}
    for serial in stand.modules:
        result = CalibrationResult.load(out / f"{serial}.json")
        truth = CalibrationResult.load(dynamic_session / "truth" / f"{serial}.json")
        assert result.method == "dynamic" and result.values.stand == pytest.approx(stand.values)
        assert result.values.delta_R_mm != truth.values.delta_R_mm   # each module's own lever arm
        alone = result.extra["session"]["alone"]["sigma"]["delta_theta_c"]
        assert stand.sigma["delta_theta_c_arcmin"] < alone
    truth_stand = CalibrationResult.load(dynamic_session / "truth" / "SN-1.json").values.stand
    for key, value in stand.values.items():
        assert abs(value - truth_stand[key]) < 4 * stand.sigma[key]


def test_static_session_runs_per_module(tmp_path, capsys):
    folder = tmp_path / "static"
    assert main(["simulate", "--modules", "2", "--positions", "6", "--dwell-s", "10", "--rate-hz", "50",
                 "--out", str(folder)]) == 0
    out = tmp_path / "static-results"
    assert main(["calibrate", str(folder), "--method", "static", "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["SN-1.json", "SN-2.json"]
    assert CalibrationResult.load(out / "SN-2.json").method == "static"
    assert "wrote 2 results in" in capsys.readouterr().out


def test_plan_shows_the_stand_bounds_shrinking(capsys):
    assert main(["plan", "--modules", "4", "--rate-hz", "50", "--oscillation-s", "20"]) == 0
    printed = capsys.readouterr().out
    rows = [line.split() for line in printed.splitlines() if line[:1] in "1234" and len(line.split()) == 7]
    assert [r[0] for r in rows] == ["1", "2", "3", "4"]
    dtheta = [float(r[2]) for r in rows]
    assert dtheta[3] == pytest.approx(dtheta[0] / 2, rel=0.1)
    assert all(abs(float(r[col]) - 1) < 0.1 for r in rows for col in (4, 5))   # dpsi, dtheta_c x sqrt(N)
    assert "module SN-1, 1 of 4, in the joint estimate" in printed


def test_simulate_and_plan_take_a_fixture_file(tmp_path, capsys):
    example = resource_dir("fixtures") / "example-8.json"
    fixture = read_fixture(example)
    folder = tmp_path / "plate"
    assert main(["simulate", "--fixture", str(example), "--rate-hz", "20", "--still-s", "1", "--oscillation-s", "1",
                 "--out", str(folder)]) == 0
    session = read_session(folder)
    assert session.serials == fixture.serials
    assert [m.meta.R_nominal_mm for m in session.modules] == list(fixture.R_nominal_mm)
    assert main(["plan", "--fixture", str(example), "--rate-hz", "20", "--oscillation-s", "20"]) == 0
    assert "module ADXL-001, 1 of 8, in the joint estimate" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["calibrate", "{empty}", "--method", "dynamic"], "no session.json"),
    (["calibrate", "{session}", "--method", "dynamic", "--track", "{tmp}/t.csv"], "--track applies to one run"),
    (["calibrate", "{session}", "--method", "dynamic", "-o", "{session}/SN-1.csv"], "is one of the inputs"),
    (["calibrate", "{session}", "--method", "dynamic", "-o", "{example}"], "is a file, not a folder"),
    (["calibrate", "{session}", "--method", "dynamic", "-o", "{session}"], "is one of the inputs"),
    (["simulate", "--modules", "0", "--out", "{tmp}/x"], "argument --modules: 0 is outside [1, 64]"),
    (["simulate", "--modules", "2", "--random-truth", "--out", "{tmp}/x"], "each module draws its own"),
    (["plan", "--modules", "2", "--target", "W0=1mg"], "--target applies to one module"),
    (["simulate", "--modules", "3", "--fixture", "{example}", "--out", "{tmp}/x"], "holds 8 modules"),
])
def test_bad_input_is_one_line_and_exit_2(dynamic_session, tmp_path, capsys, argv, message):
    (tmp_path / "empty").mkdir()
    names = {"empty": tmp_path / "empty", "session": dynamic_session, "tmp": tmp_path,
             "example": resource_dir("fixtures") / "example-8.json"}
    before = sorted(p.name for p in dynamic_session.iterdir())
    try:
        rc = main([a.format(**names) for a in argv])
    except SystemExit as refused:  # refused by the parser itself, before the command runs
        rc = refused.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert sorted(p.name for p in dynamic_session.iterdir()) == before
    assert json.loads((dynamic_session / "session.json").read_text())["modules"] == ["SN-1.csv", "SN-2.csv"]
