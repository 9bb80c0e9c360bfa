"""The angle sensors' zeros in the static budget (METHOD.md section 10, seed eq. 6): one error at
every position, a type-B source per axis whose sensitivity is the response of the fit to moving
that axis's readings by the same amount everywhere."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dwell import CalibrationInputError
from triadcal.estimator.levelling import StandCorrection
from triadcal.estimator.model import ARCMIN, AXES, MISALIGNMENT_NAMES, LevelCheck, StandErrors
from triadcal.estimator.simulate import SimulationConfig, Truth, drawn_stand, random_triad, simulate
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan
from triadcal.estimator.uncertainty import StandAccuracy, UncertaintyInputError

NAMES = (*(f"K_{a}" for a in AXES), *(f"W0_{a}" for a in AXES), *MISALIGNMENT_NAMES)


def static_run(stand: StandErrors, accuracy: dict, seed: int = 0, level_check: bool = False, noise_mg: float = 15.0):
    rng = np.random.default_rng((26, seed))
    config = SimulationConfig(Truth(random_triad(rng), stand), StaticPlan.standard(12, dwell_s=20.0),
                              sample_rate_hz=100.0, with_level_check=level_check)
    config = replace(config, imperfections=replace(config.imperfections, noise_mg=noise_mg))
    sim = simulate(config, rng)
    meta = replace(sim.run.meta, extra={**sim.run.meta.extra, "stand_accuracy": accuracy})
    return replace(sim.run, meta=meta), sim.truth.flat()


def test_each_zero_source_is_the_fit_s_response_to_a_common_shift_of_that_axis_readings():
    run, _ = static_run(StandErrors(), {"levelling_sigma_arcmin": 2.0, "angle_sensor_sigma_arcmin": 0.5,
                                        "angle_zero_sigma_arcmin": 3.0})
    result = calibrate_static(run)
    for axis in range(2):
        step = np.zeros(2)
        step[axis] = ARCMIN
        up, down = (calibrate_static(replace(run, angles_rad=run.angles_rad + sign * step)).flat() for sign in (1, -1))
        for name in NAMES:
            source = next(s for s in result.uncertainty_budget.parameters[name].type_b
                          if s.source == f"angle zero dlambda{axis + 1}")
            assert source.sigma_arcmin == 3.0
            assert source.sensitivity == pytest.approx((up[name] - down[name]) / 2, rel=1e-4, abs=1e-9), name


def test_zeros_off_by_4_and_12_arcmin_within_the_8_stated_are_within_the_stated_u():
    """The issue's stand: a sidecar stating 8' for its angle sensors (no zero field: the zeros take
    that sigma), zeros 4' and 12' off; gamma_y and gamma_z follow -dlambda2 one to one."""
    stand = StandErrors(dpsi=0.5 * ARCMIN, dtheta=-0.5 * ARCMIN, dlambda1=4 * ARCMIN, dlambda2=12 * ARCMIN)
    run, truth = static_run(stand, {"levelling_sigma_arcmin": 2.0, "angle_sensor_sigma_arcmin": 8.0}, noise_mg=1.0)
    result = calibrate_static(run)
    for name in ("gamma_y", "gamma_z"):
        error, u = result.flat()[name] - truth[name], result.flat_sigma()[name]
        assert abs(error) == pytest.approx(12.0, abs=1.5)
        assert abs(error) < 1.6 * u, (name, error, u)
    assert "zeros 8'" in result.uncertainty_budget.note


def test_stands_drawn_from_what_they_state_give_honest_normalised_errors():
    """Six stands levelled to 0.5' whose zeros are draws of the 6' stated: without the zeros in the
    budget RMS(error/u) is about 5 (gamma_z about 9); with them about 1."""
    accuracy = {"levelling_sigma_arcmin": 0.5, "angle_sensor_sigma_arcmin": 0.5, "angle_zero_sigma_arcmin": 6.0}
    ratios = []
    for seed in range(6):
        run, truth = static_run(drawn_stand(np.random.default_rng((27, seed)), 0.5, 6.0), accuracy, seed)
        result = calibrate_static(run)
        ratios += [(result.flat()[n] - truth[n]) / result.flat_sigma()[n] for n in NAMES]
    assert 0.6 < np.sqrt(np.mean(np.square(ratios))) < 1.5


def test_the_corrected_budget_takes_the_zeros_from_the_dynamic_run_and_does_not_count_them_again():
    run, _ = static_run(StandErrors(), {"levelling_sigma_arcmin": 2.0, "angle_sensor_sigma_arcmin": 0.5,
                                        "angle_zero_sigma_arcmin": 6.0})
    correction = StandCorrection((0.0, 0.0, 0.0), np.diag([0.25, 0.25, 0.25]))
    budget = calibrate_static(run, correction=correction).uncertainty_budget
    assert not any(s.startswith("angle zero") for s in budget.sources())
    assert "hold the angle sensors' zeros" in budget.note


def test_the_sidecar_states_the_zeros_apart_from_the_readings():
    stated = StandAccuracy.from_json({"levelling_sigma_arcmin": 2.0, "angle_sensor_sigma_arcmin": 0.5,
                                      "angle_zero_sigma_arcmin": 4.0})
    assert stated.angle_zero_arcmin == 4.0 and StandAccuracy.from_json(stated.to_json()) == stated
    assert StandAccuracy.from_json({"angle_sensor_sigma_arcmin": 0.5}).angle_zero_arcmin == 0.5  # absent: the same
    assert "angle_zero_sigma_arcmin" not in StandAccuracy(2.0, 0.5).to_json()
    with pytest.raises(UncertaintyInputError, match="stand_accuracy.angle_zero_sigma_arcmin must be a non-negative"):
        StandAccuracy.from_json({"angle_zero_sigma_arcmin": "6'"})
    run, _ = static_run(StandErrors(), {"angle_zero_sigma_arcmin": -1})
    with pytest.raises(CalibrationInputError, match="angle_zero_sigma_arcmin"):
        calibrate_static(run)


def test_a_level_reading_within_the_spread_of_levelling_and_zero_is_no_contradiction():
    """The reading dpsi - dlambda2 holds the zero: 8' is within levelling 2' and zeros 10' (about 10.2')."""
    accuracy = StandAccuracy(2.0, 0.5, stated=True, angle_zero_sigma_arcmin=10.0)
    assert accuracy.contradicted_by(LevelCheck(8.0)) is None
    assert accuracy.contradicted_by(LevelCheck(-15.0)) == 15.0
