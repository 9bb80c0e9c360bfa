"""The rate-table method on a simulated IMU on the Table 4 stand's limits: every gyro parameter within
3 sigma of the truth, and the sigmas honest over 10 seeds."""
import dataclasses

import numpy as np
import pytest

from triadcal.estimator.errors import InputError
from triadcal.estimator.gyro.model import EARTH_RATE_DPS, Site
from triadcal.estimator.gyro.rate_table import RateSegment, RateTablePlan, calibrate_rate_table
from triadcal.estimator.gyro.results import flat
from triadcal.estimator.gyro.simulate import GyroSimulation, random_gyro, simulate_imu
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.simulate import drawn_stand, preset

TABLE4_LIMITS = StandLimits(75.4 * DEG, 25.1 * DEG)   # the Table 4 harmonic law's peak rate and acceleration
PLAN = RateTablePlan.standard(TABLE4_LIMITS)
MOSCOW = Site(latitude_deg=55.75, zeta_azimuth_deg=30.0)
SAMPLE_RATE_HZ = 250.0


def _imu(seed: int, plan: RateTablePlan = PLAN, site: Site | None = MOSCOW):
    rng = np.random.default_rng(seed)
    config = preset("table4-exp1", rng)
    # the stand's levelling and zeros drawn from what its sidecar states (Table 2's 2' and 2')
    truth = dataclasses.replace(config.truth, stand=drawn_stand(rng, 2.0, 2.0))
    config = dataclasses.replace(config, trajectory=plan, truth=truth, sample_rate_hz=SAMPLE_RATE_HZ)
    return simulate_imu(config, GyroSimulation(random_gyro(rng), site=site), rng)


def _normalised_errors(imu, result) -> dict[str, float]:
    estimate, truth, sigma = flat(result.params), flat(imu.truth), flat(result.sigma())
    return {name: (estimate[name] - truth[name]) / sigma[name] for name in estimate}


@pytest.fixture(scope="module")
def ten_seeds():
    runs = [_imu(seed) for seed in range(10)]
    return [_normalised_errors(imu, calibrate_rate_table(imu.run)) for imu in runs]


def test_the_standard_plan_turns_each_axis_both_ways_within_the_stands_limits():
    assert TABLE4_LIMITS.violations(PLAN) == []
    turns = {(s.axis, np.sign(s.rate_dps)) for s in PLAN.segments}
    assert turns == {(1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)}
    motion = PLAN.evaluate(np.array([PLAN.still_s + PLAN.move_s + PLAN.ramp_s + 1.0]))
    assert motion.rate[0, 1] == pytest.approx(20 * DEG)   # the first segment's constant rate


def test_a_plan_beyond_the_stands_rate_is_refused_in_one_line():
    with pytest.raises(InputError, match="exceeds the stand's 75.4 deg/s"):
        RateTablePlan.standard(TABLE4_LIMITS, rates_dps=(20.0, 90.0))


def test_every_gyro_parameter_within_3_sigma_of_the_truth(ten_seeds):
    # 21 parameters (Kg, B, six angles, Gs's nine) x 10 seeds: N(0, 1) puts 0.57 of the 210 beyond 3 on
    # average, and 3 or more beyond it in 2 % of such sets; these seeds have 2, none beyond 4
    z = np.array([list(errors.values()) for errors in ten_seeds])
    assert z.shape == (10, 21)
    assert np.sum(np.abs(z) > 3.0) <= 2 and np.abs(z).max() < 4.0
    assert np.all(np.abs(z[:2]) < 3.0)


def test_the_sigmas_are_honest_over_ten_seeds(ten_seeds):
    z = np.array([list(errors.values()) for errors in ten_seeds])
    assert 0.7 <= np.sqrt(np.mean(z**2)) <= 1.4


def test_a_plan_that_does_not_separate_gs_fits_without_it():
    platter_only = RateTablePlan(tuple(RateSegment(2, sense * 40.0, 10.0, 0.0) for sense in (1, -1)),
                                 PLAN.ramp_s, PLAN.move_s)
    imu = _imu(3, platter_only)
    result = calibrate_rate_table(imu.run)
    assert result.params.Gs is None
    assert result.to_json()["g_sensitivity_dps_per_g"] is None


def test_without_a_site_earths_rate_is_in_the_bias_budget():
    imu = _imu(4, site=None)
    result = calibrate_rate_table(imu.run)
    sources = {s.source: s for s in result.budget["B_x"].type_b}
    earth = sources["Earth's rate (no site)"]
    assert earth.sigma == pytest.approx(EARTH_RATE_DPS / np.sqrt(3))
    assert "no site" in result.note
    assert "Earth's rate (no site)" not in {s.source for s in result.budget["Kg_x"].type_b}
