import json

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import read_run


def test_simulate_table4_writes_run_sidecar_and_truth(tmp_path, capsys):
    out = tmp_path / "sim-out"
    assert main(["simulate", "--preset", "table4-exp1", "--seed", "3", "--out", str(out)]) == 0
    run = read_run(out / "run.csv")
    assert run.samples == 100_000 and run.sample_rate_hz == pytest.approx(1000.0)
    assert run.meta.level_check is not None
    truth = CalibrationResult.load(out / "truth.json")
    assert truth.method == "truth" and truth.flat()["delta_psi"] == pytest.approx(30.0)
    assert "peak rate 75.4 deg/s" in capsys.readouterr().out


def test_simulate_overrides_reach_the_recording(tmp_path):
    out = tmp_path / "s"
    assert main(["simulate", "--preset", "table4-exp2", "--out", str(out), "--rate-hz", "100",
                 "--oscillation-s", "20", "--no-level-check", "--stand-arcmin", "5", "6", "7", "8"]) == 0
    run = read_run(out / "run.csv")
    assert run.samples == 3000 and run.meta.level_check is None
    stand = json.loads((out / "truth.json").read_text())["stand"]
    assert stand == pytest.approx({"delta_psi_arcmin": 5.0, "delta_theta_c_arcmin": 13.0, "delta_lambda2_arcmin": 8.0})


def test_simulate_static_plan_from_the_dynamic_preset(tmp_path):
    out = tmp_path / "st"
    assert main(["simulate", "--preset", "table4-exp1", "--positions", "6", "--dwell-s", "5",
                 "--rate-hz", "50", "--out", str(out)]) == 0
    run = read_run(out / "run.csv")
    assert np.degrees(run.angles_rad[:, 0]).max() == pytest.approx(180.0)


def test_impossible_options_give_one_line_and_exit_2(tmp_path, capsys):
    assert main(["simulate", "--preset", "static-12", "--oscillation-s", "5", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "static" in err
    assert main(["simulate", "--preset", "table4-exp1", "--dwell-s", "5", "--out", str(tmp_path)]) == 2
    assert "--dwell-s applies to a static plan" in capsys.readouterr().err


def test_truth_can_be_set_from_a_file_or_drawn(tmp_path):
    first = tmp_path / "a"
    assert main(["simulate", "--preset", "table5-like", "--rate-hz", "20", "--out", str(first)]) == 0
    again = tmp_path / "b"
    assert main(["simulate", "--preset", "table4-exp1", "--rate-hz", "20", "--truth", str(first / "truth.json"),
                 "--out", str(again)]) == 0
    a = CalibrationResult.load(first / "truth.json").flat()
    b = CalibrationResult.load(again / "truth.json").flat()
    assert b == pytest.approx(a)
    drawn = tmp_path / "c"
    assert main(["simulate", "--preset", "table4-exp1", "--rate-hz", "20", "--random-truth", "--seed", "9",
                 "--out", str(drawn)]) == 0
    c = CalibrationResult.load(drawn / "truth.json").flat()
    assert c["K_x"] != pytest.approx(174 * 1.005) and c["delta_psi"] == pytest.approx(30.0)


def test_oscillation_zero_is_a_still_run_and_calibrate_says_it_is_not_dynamic(tmp_path, capsys):
    out = tmp_path / "still"
    assert main(["simulate", "--preset", "table4-exp1", "--rate-hz", "50", "--oscillation-s", "0", "--still-s", "4",
                 "--out", str(out)]) == 0
    run = read_run(out / "run.csv")
    assert run.duration_s == pytest.approx(4.0, abs=0.03) and np.ptp(run.angles_rad) == 0.0
    assert "peak rate 0.0 deg/s" in capsys.readouterr().out
    assert main(["calibrate", str(out / "run.csv"), "--method", "dynamic"]) == 2
    err = capsys.readouterr().err
    assert "not a dynamic run: the platter never turned" in err and err.count("\n") == 1


def test_a_run_shorter_than_one_filter_step_is_named_not_a_traceback(tmp_path, capsys):
    out = tmp_path / "short"
    assert main(["simulate", "--preset", "table4-exp1", "--rate-hz", "100", "--oscillation-s", "0.1",
                 "--still-s", "0.2", "--out", str(out)]) == 0
    assert main(["calibrate", str(out / "run.csv"), "--method", "dynamic"]) == 2
    err = capsys.readouterr().err
    assert "fewer than the dynamic filter's warm-up" in err and err.count("\n") == 1 and "Traceback" not in err


def test_simulate_refuses_to_overwrite_a_run_unless_told(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["simulate", "--preset", "table4-exp1", "--rate-hz", "20", "--oscillation-s", "5", "--out", str(out)]
    assert main(argv) == 0
    before = (out / "run.csv").read_bytes()
    assert main([*argv[:-2], "--seed", "7", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds a run already (run.csv, run.json, truth.json)" in err and "--overwrite" in err
    assert (out / "run.csv").read_bytes() == before
    assert main([*argv, "--seed", "7", "--overwrite"]) == 0
    assert (out / "run.csv").read_bytes() != before

