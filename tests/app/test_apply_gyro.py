"""`triadcal apply --gyro`: a rate-table IMU run's raw gyro outputs turned into deg/s read the true
inertial rate within the gyro's noise, its g-sensitivity taken out with the corrected f."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.gyro.model import Site
from triadcal.estimator.gyro.rate_table import RateTablePlan
from triadcal.estimator.gyro.results import GyroResult, GyroUncertainty, flat
from triadcal.estimator.gyro.runfile import write_gyro_run
from triadcal.estimator.gyro.simulate import GyroSimulation, random_gyro, simulate_imu, true_rate_dps
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset

NOISE_DPS = 0.1


@pytest.fixture(scope="module")
def imu(tmp_path_factory):
    rng = np.random.default_rng(5)
    plan = RateTablePlan.standard(StandLimits(75.4 * DEG, 25.1 * DEG), rates_dps=(60.0,), turn_s=4.0, still_s=2.0)
    config = dataclasses.replace(preset("table4-exp1", rng), trajectory=plan, sample_rate_hz=200.0)
    sim = simulate_imu(config, GyroSimulation(random_gyro(rng), noise_dps=NOISE_DPS, site=Site(55.75, 30.0)), rng)
    d = tmp_path_factory.mktemp("apply_gyro")
    write_gyro_run(d / "run.csv", sim.run)
    record = CalibrationRecord("SN-7", "tester", "virtual", "2026-12-22T15:00:00Z", "0.1.0")
    CalibrationFile(sim.accel.truth, record).save(d / "cal.json")
    GyroResult("truth", sim.truth, {n: GyroUncertainty(0.0) for n in flat(sim.truth)}).save(d / "gyro.json")
    return sim, config, d


def test_the_gyro_columns_read_the_true_rate_within_the_noise(imu):
    sim, config, d = imu
    assert main(["apply", str(d / "cal.json"), str(d / "run.csv"), "--gyro", str(d / "gyro.json"),
                 "-o", str(d / "out.csv")]) == 0
    assert (d / "out.csv").read_text().splitlines()[0] == "t_s,fx_g,fy_g,fz_g,wx_dps,wy_dps,wz_dps"
    table = np.loadtxt(d / "out.csv", delimiter=",", skiprows=1)
    error = table[:, 4:] - true_rate_dps(config, table[:, 0], sim.run.site)
    assert np.sqrt((error**2).mean(axis=0)) == pytest.approx([NOISE_DPS] * 3, rel=0.05)
    # the mean error, 0.0004 deg/s of noise, far below the 0.05 (deg/s)/g x 1 g Gs would leave
    assert np.abs(error.mean(axis=0)).max() < 0.003


def test_a_gyro_result_on_a_run_without_gyro_columns_is_refused_in_one_line(imu, tmp_path, refused):
    _, _, d = imu
    write_run(tmp_path / "plain.csv", imu[0].accel.run)
    assert main(["apply", str(d / "cal.json"), str(tmp_path / "plain.csv"), "--gyro", str(d / "gyro.json"),
                 "-o", str(tmp_path / "out.csv")]) == 2
    refused("plain.csv", "no gyro columns", "--gyro")
    assert not (tmp_path / "out.csv").exists()


def test_the_gyro_result_is_never_overwritten(imu, refused):
    _, _, d = imu
    assert main(["apply", str(d / "cal.json"), str(d / "run.csv"), "--gyro", str(d / "gyro.json"),
                 "-o", str(d / "gyro.json")]) == 2
    refused("-o", "--gyro", "is one of the inputs")
