"""The seed's thermal term measured instead of assumed: k_T as filter states (docs/dynamic.md)."""
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from triadcal.estimator.budget import SEED_K_T_MG_PER_C, measured_temperature
from triadcal.estimator.dynamic import DynamicCalibrator, calibrate_dynamic
from triadcal.estimator.dynamic.thermal import TemperatureLine, step_means
from triadcal.estimator.results import CalibrationResult

HERE = Path(__file__).parent


def _warming_run(simulated_run, warming_C_per_h, slope_mg_per_C, **overrides):
    """table4-exp1 warming at the rate, x's zero offset moving by the slope (y and z not at all)."""
    sim = simulated_run(seed=2, warming_C_per_h=warming_C_per_h, **overrides)
    k_x = sim.run.meta.nominal().K[0]
    sim = simulated_run(seed=2, warming_C_per_h=warming_C_per_h,
                        bias_thermal_slope_per_C=(slope_mg_per_C * 1e-3 * k_x, 0.0, 0.0), **overrides)
    return sim, slope_mg_per_C * 1e-3 * k_x


def test_run_without_temperature_gives_the_values_of_before(simulated_run):
    # no_temperature_result.json: this run calibrated by the code before k_T existed.
    sim = simulated_run(seed=7, oscillation_s=40.0)
    assert sim.run.temp_C is None
    result = calibrate_dynamic(sim.run)
    before = json.loads((HERE / "no_temperature_result.json").read_text())
    for key, now in (("values", result.flat()), ("sigma", result.flat_sigma())):
        assert now.keys() == before[key].keys()
        for name, value in before[key].items():
            assert (now[name] is None) == (value is None), name
            if value is not None:
                assert now[name] == pytest.approx(value, rel=1e-12, abs=1e-12), (key, name)
    basis = result.extra["budget"]["items"][0]["basis"]
    assert basis.startswith("assumed (the run reports no temperature)")
    assert "thermal" not in result.to_json()


def test_warming_run_estimates_k_T_and_the_biases_lose_the_drift(simulated_run, normalised_errors):
    # 40 degC/h and 2 mg/degC on x: 2.2 mg of drift over the run, W0_x was ~9 sigma off without k_T.
    sim, k_T_x = _warming_run(simulated_run, 40.0, 2.0)
    result = calibrate_dynamic(sim.run)
    values, sigma = result.flat(), result.flat_sigma()
    assert abs(values["k_T_x"] - k_T_x) < 3 * sigma["k_T_x"]
    assert abs(values["k_T_y"]) < 3 * sigma["k_T_y"] and abs(values["k_T_z"]) < 3 * sigma["k_T_z"]
    errors = normalised_errors(result, sim.truth)
    assert max(abs(errors[f"W0_{a}"]) for a in "xyz") < 3.0
    without = normalised_errors(calibrate_dynamic(replace(sim.run, temp_C=None)), sim.truth)
    assert abs(without["W0_x"]) > 5.0          # what the drift did before
    assert result.extra["thermal"]["rate_C_per_h"] == pytest.approx(40.0, rel=0.05)
    item = result.extra["budget"]["items"][0]
    assert item["basis"].startswith("estimated") and item["mg"] < 0.5


def test_the_briefs_warming_run_k_T_within_three_sigma(simulated_run):
    sim, k_T_x = _warming_run(simulated_run, 20.0, 0.5)
    result = calibrate_dynamic(sim.run)
    assert result.flat()["k_T_x"] == pytest.approx(k_T_x, abs=3 * result.flat_sigma()["k_T_x"])
    back = CalibrationResult.from_json(json.loads(json.dumps(result.to_json())))
    assert back.flat()["k_T_x"] == result.flat()["k_T_x"]
    assert back.flat_sigma()["k_T_x"] == result.flat_sigma()["k_T_x"]


def test_a_steady_temperature_shows_no_k_T_and_the_budget_takes_the_measured_change(simulated_run):
    sim = simulated_run(seed=3, oscillation_s=40.0, report_temperature=True)
    assert sim.run.temp_C is not None
    result = calibrate_dynamic(sim.run)
    assert result.flat()["k_T_x"] is None and result.flat_sigma()["k_T_x"] is None
    assert result.extra["thermal"]["k_T"].startswith("not shown")
    item = result.extra["budget"]["items"][0]
    assert item["basis"].startswith("measured") and item["mg"] < 1e-3   # the assumed term: 0.17 mg


def test_measured_item_is_the_seeds_slope_times_the_change():
    assert SEED_K_T_MG_PER_C == pytest.approx(1.2)
    item = measured_temperature(-0.5, -18.0, 100.0)
    assert item.mg == pytest.approx(0.6)
    assert "-18 degC/h" in item.basis and "measured" in item.basis


def test_temperature_line_and_step_means():
    line = TemperatureLine(25.0)
    t = np.linspace(0.0, 100.0, 201) + 1e4       # late stamps: the sums stay conditioned
    line.add(t[:50], 25.0 + 0.01 * (t[:50] - 1e4))
    line.add(t[50:], 25.0 + 0.01 * (t[50:] - 1e4))
    assert line.rate_C_per_s == pytest.approx(0.01, rel=1e-9)
    assert line.change_C == pytest.approx(1.0, rel=1e-9)
    temp = np.arange(10.0)
    assert step_means(temp, np.array([0, 3, 9])) == pytest.approx([2.0, 6.5])


def test_temperature_comes_with_every_chunk_or_none(simulated_run):
    sim = simulated_run(seed=3, oscillation_s=5.0)
    with_temp = DynamicCalibrator(sim.run.meta, temperature=True)
    with pytest.raises(ValueError, match="temp_C"):
        with_temp.update(sim.run.t[:10], sim.run.angles_rad[:10], sim.run.outputs[:10])
    without = DynamicCalibrator(sim.run.meta)
    with pytest.raises(ValueError, match="temp_C"):
        without.update(sim.run.t[:10], sim.run.angles_rad[:10], sim.run.outputs[:10], np.zeros(10))


def test_calibrate_prints_k_T_of_a_warming_run_read_from_its_file(tmp_path, capsys):
    from triadcal.app.cli import main
    assert main(["simulate", "--preset", "table4-exp1", "--seed", "2", "--warming-C-per-h", "40",
                 "--thermal-slope", "0.35", "0", "0", "--out", str(tmp_path)]) == 0
    out = tmp_path / "dynamic.json"
    assert main(["calibrate", str(tmp_path / "run.csv"), "--method", "dynamic", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "k_T_x" in printed and "mV/degC" in printed
    assert "temperature: W0 at 25.00 degC" in printed and "+40 degC/h" in printed
    assert "estimated: k_T is a state of the filter" in printed
    result = CalibrationResult.load(out)
    assert abs(result.flat()["k_T_x"] - 0.35) < 3 * result.flat_sigma()["k_T_x"]
