"""The two clocks (METHOD.md section 9): the filter estimates the offset and drift between
the angle and output streams along with the model's parameters, and says so in one line
when they are beyond what it can pull in."""
import json

import numpy as np
import pytest

from triadcal.estimator.crlb import cramer_rao
from triadcal.estimator.dynamic import TimingError, calibrate_dynamic
from triadcal.estimator.results import CalibrationResult


def test_table4_exp1_with_8_ms_offset_and_minus_60_ppm_drift(simulated_run, normalised_errors):
    """The issue's acceptance run (oscillation shortened to 40 s for the test's time): every
    parameter, the offset and the drift within 3 sigma."""
    sim = simulated_run(seed=11, oscillation_s=40.0, angle_offset_ms=8.0, clock_drift_ppm=-60.0)
    result = calibrate_dynamic(sim.run)
    errors = normalised_errors(result, sim.truth)
    assert {"offset_ms", "drift_ppm"} <= set(errors)
    assert max(abs(e) for e in errors.values()) < 3.0, errors
    # Honest and no wider than need be: the sigmas are this run's Cramér–Rao bound (0.33 ms and 10 ppm;
    # 0.138 ms and 2.18 ppm for the full 100 s run, where the filter reports 0.138 and 2.19).
    bound = cramer_rao(sim.config, level_sigma_arcmin=sim.config.imperfections.level_sigma_arcsec / 60.0)
    for name in ("offset_ms", "drift_ppm"):
        assert 0.9 < result.flat_sigma()[name] / bound.sigma[name] < 1.1, (name, result.flat_sigma()[name])


@pytest.mark.parametrize("drift_ppm", [200.0, -200.0])
def test_converges_from_zero_for_20_ms_and_200_ppm(simulated_run, normalised_errors, drift_ppm):
    sim = simulated_run(seed=12, oscillation_s=30.0, angle_offset_ms=20.0, clock_drift_ppm=drift_ppm)
    errors = normalised_errors(calibrate_dynamic(sim.run), sim.truth)
    assert max(abs(e) for e in errors.values()) < 3.5, errors


@pytest.mark.parametrize("offset_ms, drift_ppm", [(200.0, 0.0), (0.0, 1e4)])
def test_timing_beyond_the_pull_in_says_so(simulated_run, offset_ms, drift_ppm):
    """A 200 ms offset, or clocks 1 % apart: one line naming the problem and the fix, no numbers."""
    sim = simulated_run(seed=13, oscillation_s=20.0, sample_rate_hz=500.0, angle_offset_ms=offset_ms,
                        clock_drift_ppm=drift_ppm)
    with pytest.raises(TimingError, match="disagree in time beyond what the filter can pull in") as err:
        calibrate_dynamic(sim.run)
    assert "\n" not in str(err.value) and "--angle-offset-ms" in str(err.value)


def test_timing_round_trips_and_old_results_load(simulated_run, tmp_path):
    sim = simulated_run(seed=14, oscillation_s=10.0, sample_rate_hz=200.0, angle_offset_ms=3.0)
    result = calibrate_dynamic(sim.run)
    doc = result.to_json()
    assert set(doc["timing"]) == set(doc["sigma"]["timing"]) == {"offset_ms", "drift_ppm"}
    result.save(tmp_path / "r.json")
    again = CalibrationResult.load(tmp_path / "r.json")
    assert again.flat()["offset_ms"] == pytest.approx(result.flat()["offset_ms"])
    assert again.flat_sigma()["drift_ppm"] == pytest.approx(result.flat_sigma()["drift_ppm"])
    del doc["timing"], doc["sigma"]["timing"]                    # written before METHOD.md section 9
    (tmp_path / "old.json").write_text(json.dumps(doc))
    old = CalibrationResult.load(tmp_path / "old.json")
    assert "offset_ms" not in old.flat() and old.values.timing is None
    assert np.isclose(old.flat()["K_x"], result.flat()["K_x"])
