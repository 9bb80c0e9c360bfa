"""The gyro triad on the command line (issue 27): simulate --imu, calibrate --triad."""
from __future__ import annotations

import json

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.gyro.results import GyroResult, flat
from triadcal.estimator.gyro.runfile import read_gyro_run


@pytest.fixture(scope="module")
def rate_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("imu")
    assert main(["simulate", "--imu", "--rate-table", "--rate-hz", "250", "--site", "55.75", "30", "--seed", "4",
                 "--out", str(out)]) == 0
    return out


def test_simulate_imu_writes_gyro_columns_the_gyro_block_and_the_gyro_truth(rate_table):
    imu = read_gyro_run(rate_table / "run.csv")
    assert imu.gyro is not None and imu.gyro.shape == (imu.run.samples, 3)
    assert imu.site is not None and imu.site.latitude_deg == 55.75
    assert imu.run.duration_s == pytest.approx(450.8, abs=0.5)   # the rate-table plan's 451 s
    truth = GyroResult.load(rate_table / "gyro_truth.json")
    assert truth.params.Kg == pytest.approx(imu.spec.Kg_nominal_per_dps, rel=0.02)


def test_the_rate_table_run_calibrates_the_gyro_within_4_sigma(rate_table, tmp_path, capsys):
    out = tmp_path / "g.json"
    assert main(["calibrate", str(rate_table / "run.csv"), "--triad", "gyro", "--gyro-output", str(out)]) == 0
    assert "rate-table method" in capsys.readouterr().out
    result, truth = GyroResult.load(out), GyroResult.load(rate_table / "gyro_truth.json")
    estimate, sigma, true = flat(result.params), flat(result.sigma()), flat(truth.params)
    z = np.array([(estimate[n] - true[n]) / sigma[n] for n in estimate])
    assert len(z) == 21 and np.abs(z).max() < 4


def test_both_triads_write_one_result_file_each(rate_table, tmp_path):
    accel, gyro = tmp_path / "a.json", tmp_path / "g.json"
    assert main(["calibrate", str(rate_table / "run.csv"), "--triad", "both", "--method", "dynamic",
                 "-o", str(accel), "--gyro-output", str(gyro)]) == 0
    assert json.loads(accel.read_text())["method"] == "dynamic"
    assert GyroResult.load(gyro).method == "rate-table"


@pytest.mark.parametrize("argv, parts", [
    (["--triad", "gyro", "-o", "{d}/a.json"], ["-o", "--gyro-output"]),
    (["--triad", "gyro", "--method", "static"], ["--method", "accelerometers"]),
    (["--method", "static", "--gyro-output", "{d}/g.json"], ["--gyro-output", "--triad"]),
    (["--triad", "gyro", "--gyro-output", "{run}"], ["--gyro-output", "is one of the inputs"]),
    (["--triad", "both", "--method", "dynamic", "-o", "{d}/a.json", "--gyro-output", "{d}/a.json"],
     ["--gyro-output", "-o"]),
])
def test_options_that_do_not_fit_the_triad_are_refused_in_one_line(rate_table, tmp_path, refused, argv, parts):
    run = rate_table / "run.csv"
    argv = [a.format(d=tmp_path, run=run) for a in argv]
    assert main(["calibrate", str(run), *argv]) == 2
    refused(*parts)
    assert not list(tmp_path.iterdir())


def test_a_run_without_gyro_columns_is_refused_before_the_accelerometers_work(tmp_path, capsys, refused):
    assert main(["simulate", "--preset", "static-12", "--dwell-s", "3", "--rate-hz", "50", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "run.csv"), "--triad", "both", "--method", "static",
                 "-o", str(tmp_path / "a.json")]) == 2
    refused("run.csv", "no gyro columns")
    assert not (tmp_path / "a.json").exists()


def test_imu_options_need_imu(tmp_path, refused):
    assert main(["simulate", "--rate-table", "--out", str(tmp_path / "x")]) == 2
    refused("--rate-table", "--imu")
