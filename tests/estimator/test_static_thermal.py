"""The static budget takes the dwells' measured temperatures (docs/static_scalar.md)."""
import json
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.budget import SEED_K_T_MG_PER_C, run_temperature
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import THERMAL_SOURCE, calibrate_static
from triadcal.estimator.uncertainty import TypeBSource, UncertaintyBudget


def _static_run(**overrides):
    rng = np.random.default_rng(5)
    return simulate(with_overrides(preset("static-12", rng), **overrides), rng).run


def test_a_warming_static_run_has_the_temperature_source_and_a_steady_one_next_to_none():
    warming = calibrate_static(_static_run(warming_C_per_h=60.0))
    without = calibrate_static(replace(_static_run(warming_C_per_h=60.0), temp_C=None))
    part = warming.uncertainty_budget.parameters["W0_x"]
    source = next(s for s in part.type_b if s.source == THERMAL_SOURCE)
    assert source.unit == "mg/degC" and source.sigma_arcmin == SEED_K_T_MG_PER_C
    assert source.contribution > 0.0
    assert THERMAL_SOURCE not in without.uncertainty_budget.sources()
    assert warming.flat_sigma()["W0_x"] > without.flat_sigma()["W0_x"]
    assert "measured temperatures span" in warming.uncertainty_budget.note
    # The same values: the temperature enters the budget, not the fit.
    assert warming.flat()["W0_x"] == without.flat()["W0_x"]
    steady = calibrate_static(_static_run(report_temperature=True))
    assert max(s.contribution for p in steady.uncertainty_budget.parameters.values() for s in p.type_b
               if s.source == THERMAL_SOURCE) < 1e-2 * max(steady.flat_sigma()[n] for n in ("W0_x", "K_x"))


def test_the_sensitivity_is_the_fits_response_to_the_drift():
    # A drift of exactly k_T = 1 mg/degC on x moves W0_x by the sensitivity (the fit is linear in the outputs).
    run = _static_run(warming_C_per_h=60.0)
    k_x = run.meta.nominal().K[0]
    result = calibrate_static(run)
    drifted = replace(run, outputs=run.outputs + np.outer(run.temp_C - run.temp_C.mean(), [1e-3 * k_x, 0.0, 0.0]))
    moved = calibrate_static(drifted).flat()["K_x"] - result.flat()["K_x"]
    sens = next(s for s in result.uncertainty_budget.parameters["K_x"].type_b if s.source == THERMAL_SOURCE)
    assert abs(moved) == pytest.approx(abs(sens.sensitivity), rel=0.05)


def test_a_source_in_its_own_unit_round_trips_and_an_arcmin_one_reads_as_before():
    source = TypeBSource(THERMAL_SOURCE, 1.2, 0.03, "mg/degC")
    doc = source.to_json()
    assert doc["unit"] == "mg/degC" and "sigma_arcmin" not in doc
    assert TypeBSource.from_json(doc, "b") == source
    old = {"source": "levelling dpsi", "sigma_arcmin": 2.0, "sensitivity_per_arcmin": 0.1}
    assert TypeBSource.from_json(old, "b") == TypeBSource("levelling dpsi", 2.0, 0.1)
    assert "sens. /mg/degC" in UncertaintyBudget.from_json(
        {"parameters": {"W0_x": {"type_a": 0.1, "type_b": [doc]}}}).rows()[0][3]


def test_the_result_file_keeps_the_source():
    result = calibrate_static(_static_run(warming_C_per_h=60.0))
    back = CalibrationResult.from_json(json.loads(json.dumps(result.to_json())))
    assert back.uncertainty_budget == result.uncertainty_budget


def test_the_reports_budget_table_names_the_sources_unit():
    from triadcal.app.report.content import verdicts
    from triadcal.app.report.pages import budget_table_rows
    from triadcal.estimator.requirements import stand_requirements

    run = _static_run(warming_C_per_h=60.0)
    result = calibrate_static(run)
    header = budget_table_rows(result.uncertainty_budget, verdicts(result, run, stand_requirements(), 2.0))[0]
    assert f"{THERMAL_SOURCE} (1.2 mg/degC)" in header and "levelling dpsi (2')" in header


def test_the_reports_methodical_budget_takes_a_static_runs_measured_temperature():
    from triadcal.app.report.content import budget_rows

    run = _static_run(warming_C_per_h=60.0)
    rows, _ = budget_rows(run, [calibrate_static(run)])
    temperature = next(r for r in rows if r[0] == "temperature")
    change = 60.0 * run.duration_s / 3600.0
    assert temperature[1].startswith("measured") and "+60 degC/h" in temperature[1]
    assert float(temperature[2]) == pytest.approx(SEED_K_T_MG_PER_C * change, rel=0.05)


def test_run_temperature_is_assumed_without_temp_C_and_measured_with_it():
    t = np.linspace(0.0, 360.0, 1001)
    assert run_temperature(t, None, 360.0).basis.startswith("assumed")
    item = run_temperature(t, 25.0 - t / 360.0, 360.0)          # cooling by 1 degC, 10 degC/h
    assert item.basis.startswith("measured") and "-10 degC/h" in item.basis
    assert item.mg == pytest.approx(SEED_K_T_MG_PER_C)
