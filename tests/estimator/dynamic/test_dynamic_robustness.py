"""What a real stand adds to the seed's model: angle-sensor noise and delay, other sample
rates, no level reading. Runs are shortened where the physics allows (the bound scales
with the run), and each result is judged against its own reported sigma.

With 18 parameters a run of an honest estimator has a 5 % chance that one of them lies
beyond 3 sigma; these runs allow 3.5 (0.8 % for all 18), the main acceptance test
(test_dynamic_cli.py) keeps 3.
"""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dynamic import DynamicCalibrator, DynamicOptions, calibrate_dynamic
from triadcal.estimator.dynamic.layout import LEVEL_DEPENDENT, NOT_SEPARABLE_NOTE
from triadcal.estimator.model import DEG
from triadcal.estimator.runfile import RunMeta
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import FunctionMotion, smoothstep5

LIMIT = 3.5


def _worst(errors):
    name = max(errors, key=lambda k: abs(errors[k]))
    return abs(errors[name]), name


@pytest.mark.parametrize("noise_arcsec", [2.0, 5.0])
def test_angle_sensor_noise(simulated_run, normalised_errors, noise_arcsec):
    sim = simulated_run(seed=31, oscillation_s=40.0, angle_noise_arcsec=noise_arcsec)
    result = calibrate_dynamic(sim.run)
    worst, name = _worst(normalised_errors(result, sim.truth))
    assert worst < LIMIT, (name, worst)
    # The filter measured the sensor's noise from the readings and weighted B2 by it.
    assert result.extra["filter"]["angle_noise_arcsec"] == pytest.approx(noise_arcsec, rel=0.05)


@pytest.mark.parametrize("offset_ms", [0.01, 1.0])
def test_angle_offset_and_its_budget(simulated_run, normalised_errors, offset_ms):
    sim = simulated_run(seed=32, oscillation_s=40.0, sample_rate_hz=500.0, angle_offset_ms=offset_ms)
    result = calibrate_dynamic(sim.run)
    worst, name = _worst(normalised_errors(result, sim.truth))
    assert worst < LIMIT, (name, worst)
    # The budget's angle delay is the lag the estimation leaves (its sigma), at the run's own peak rate.
    budget = {item["name"]: item for item in result.extra["budget"]["items"]}
    peak = result.extra["filter"]["peak_rate_deg_s"] * DEG
    tau_s = budget["angle delay"]["mg"] / (1e3 * peak)
    assert result.flat_sigma()["offset_ms"] * 1e-3 <= tau_s < 3 * result.flat_sigma()["offset_ms"] * 1e-3
    assert 85 < result.extra["filter"]["peak_rate_deg_s"] < 95   # |w| of the seed's law: 75 and 47 deg/s axes


def test_a_known_angle_offset_is_compensated(simulated_run):
    """1 ms of offset held at 0 shifts the estimates (same noise); holding it at 1 ms brings them back."""
    def estimates(offset_ms, given_ms):
        sim = simulated_run(seed=36, oscillation_s=40.0, angle_offset_ms=offset_ms)
        return calibrate_dynamic(sim.run, DynamicOptions(estimate_timing=False, angle_offset_ms=given_ms))

    reference = estimates(0.0, 0.0)

    def largest_shift(result):
        return max(abs(result.flat()[k] - reference.flat()[k]) / reference.flat_sigma()[k] for k in result.flat()
                   if reference.flat_sigma()[k] is not None)

    assert largest_shift(estimates(1.0, 0.0)) > 0.5
    assert largest_shift(estimates(1.0, 1.0)) < 0.02
    assert reference.flat_sigma()["offset_ms"] is None        # given, not estimated
    with pytest.raises(ValueError, match="angle_offset_ms"):
        DynamicCalibrator(RunMeta(), DynamicOptions(angle_offset_ms=150.0))   # beyond the lag the filter follows


@pytest.mark.parametrize("rate_hz, oscillation_s", [(100.0, 60.0), (2000.0, 30.0)])
def test_sample_rates(simulated_run, normalised_errors, rate_hz, oscillation_s):
    sim = simulated_run(seed=33, oscillation_s=oscillation_s, sample_rate_hz=rate_hz)
    result = calibrate_dynamic(sim.run)
    worst, name = _worst(normalised_errors(result, sim.truth))
    assert worst < LIMIT, (name, worst)
    # At least five samples per filter step: 20 Hz steps at 100 Hz, 100 Hz steps at 2 kHz.
    assert result.extra["filter"]["step_hz"] == pytest.approx(min(100.0, rate_hz / 5), rel=0.01)


def test_without_level_reading_three_values_are_null(simulated_run, normalised_errors):
    sim = simulated_run(seed=34, oscillation_s=40.0, sample_rate_hz=500.0, with_level_check=False)
    result = calibrate_dynamic(sim.run)
    values, sigma = result.flat(), result.flat_sigma()
    for name in LEVEL_DEPENDENT:
        assert values[name] is None and sigma[name] is None
    assert NOT_SEPARABLE_NOTE in result.notes
    assert result.to_json()["stand"]["delta_lambda2_arcmin"] is None
    worst, name = _worst(normalised_errors(result, sim.truth))
    assert worst < LIMIT, (name, worst)
    assert len(normalised_errors(result, sim.truth)) == 17   # 18 less the three, and the two clocks


def test_any_smooth_motion_not_only_the_seed_law(normalised_errors):
    """The filter uses the recorded readings only: another smooth motion works as well."""
    def motion(t):
        ramp = smoothstep5((np.asarray(t) - 3.0) / 8.0)[0]
        return (ramp * (np.radians(200) * np.sin(2 * np.pi * t / 23) + np.radians(40) * np.sin(2 * np.pi * t / 7)),
                ramp * np.radians(70) * np.sin(2 * np.pi * t / 9 + 0.5))

    rng = np.random.default_rng(35)
    config = replace(with_overrides(preset("table4-exp2", rng), sample_rate_hz=500.0),
                     trajectory=FunctionMotion(motion, duration_s=50.0))
    sim = simulate(config, rng)
    result = calibrate_dynamic(sim.run)
    worst, name = _worst(normalised_errors(result, sim.truth))
    assert worst < LIMIT, (name, worst)
    assert result.flat_sigma()["dR_x"] < 2.0        # the motion excites the lever arm
