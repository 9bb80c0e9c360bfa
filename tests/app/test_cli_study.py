"""`triadcal study`: tiny Monte-Carlo runs (one seed, 50 Hz, short runs) checked against physics;
the full studies' figures are in docs/studies.md."""
import csv

import pytest

from triadcal.app.cli import main
from triadcal.estimator.model import ARCMIN
from triadcal.estimator.study import StudyPoint, duration_points, levelling_points

TINY = ["--seeds", "1", "--rate-hz", "50"]


def test_levelling_study_in_two_processes_shows_the_static_bias_and_the_dynamic_invariance(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(["study", "levelling", "--out", str(out), *TINY, "--levelling-arcmin", "60",
                 "--oscillation-s", "20", "--dwell-s", "4", "--processes", "2"]) == 0
    rows = {r["method"]: r for r in csv.DictReader((out / "levelling.csv").open())}
    assert set(rows) == {"static", "dynamic"} and rows["static"]["levelling_arcmin"] == "60"
    static, dynamic = ({k: float(v) for k, v in rows[m].items() if k != "method"} for m in ("static", "dynamic"))
    # 60' about each axis tilts gravity by g * 60' = 17.5 mg on the axes across it: the static
    # method takes the stand as level, so its W0 and angles carry that error ...
    tilt_mg = 1e3 * 60 * ARCMIN
    assert 0.3 * tilt_mg < static["W0_rms_error_mg"] < 1.2 * tilt_mg
    assert static["angles_rms_error_arcmin"] > 20
    # ... and states it (the level reading contradicts the 2' spec, so u takes 60'), while the
    # dynamic method estimates the stand's errors and is left with its noise-limited error
    assert static["W0_rms_u_mg"] > 0.5 * static["W0_rms_error_mg"]
    assert dynamic["W0_rms_error_mg"] < 0.15 * static["W0_rms_error_mg"]
    assert dynamic["angles_rms_error_arcmin"] < 0.3 * static["angles_rms_error_arcmin"]
    assert (out / "levelling.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in capsys.readouterr().out


def test_study_points_cover_both_methods_and_the_durations():
    points = duration_points((30.0,), (5.0, 180.0))
    assert [(p.method, p.duration_s) for p in points] == [("dynamic", 40.0), ("static", 126.0), ("static", 2226.0)]
    assert {p.method for p in levelling_points((0.0, 30.0))} == {"static", "dynamic"}
    assert StudyPoint("dynamic", 0.0, 90.0).duration_s == 100.0


@pytest.mark.parametrize("argv, message", [
    (["levelling", "--seeds", "0"], "seeds must be at least 1"),
    (["levelling", "--levelling-arcmin", "0,x"], "expected numbers separated by commas"),
    (["levelling", "--levelling-arcmin", "-5"], "levelling errors must be zero or positive"),
    (["duration", "--oscillation-s", "0"], "oscillation time must be positive"),
    (["duration", "--processes", "0"], "processes must be at least 1"),
    (["duration", "--noise-mg", "0"], "output noise must be positive"),
])
def test_bad_study_settings_give_one_line_and_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "never"
    assert main(["study", argv[0], "--out", str(out), *argv[1:]]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()

