"""Uncertainty as a calibration lab states it (METHOD.md section 10), against the simulator's truth:
type B from the stand's levelling, one verdict that never passes what the truth contradicts, and the
static method corrected by a dynamic run's levelling."""
import json
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.deviation import deviation
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.levelling import LevellingSourceError, StandCorrection
from triadcal.estimator.model import ARCMIN, MISALIGNMENT_NAMES, StandErrors
from triadcal.estimator.requirements import RequirementStatus, stand_requirements
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan
from triadcal.estimator.uncertainty import StandAccuracy, UncertaintyBudget
from triadcal.estimator.verdict import judge

LEVELLING_ONLY = StandAccuracy(2.0, 0.0, stated=True)  # the virtual stand's angle readings are exact


def static_on(config, rng, dwell_s=30.0, **changes):
    return simulate(with_overrides(config, trajectory=StaticPlan.standard(12, dwell_s=dwell_s), **changes), rng)


def test_levelling_type_b_makes_the_normalised_errors_honest_over_20_seeds():
    """Stands misleveled by draws of N(0, 2') that state 2': (estimate - truth)/u ~ N(0, 1), where the
    dwell noise alone (type A) claims a sigma several times too small."""
    with_b, only_a = [], []
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        config = preset("static-12", rng)
        stand = StandErrors(dpsi=rng.normal(0, 2.0) * ARCMIN, dtheta=rng.normal(0, 2.0) * ARCMIN)
        sim = static_on(replace(config, truth=replace(config.truth, stand=stand)), rng, dwell_s=60.0,
                        stand_accuracy=LEVELLING_ONLY)
        result = calibrate_static(sim.run)
        truth, budget = sim.truth.flat(), result.uncertainty_budget.parameters
        for name in ("W0_x", "W0_y", "W0_z", *MISALIGNMENT_NAMES):
            error = result.flat()[name] - truth[name]
            with_b.append(error / result.flat_sigma()[name])
            only_a.append(error / budget[name].type_a)
    rms_b, rms_a = np.sqrt(np.mean(np.square(with_b))), np.sqrt(np.mean(np.square(only_a)))
    assert 0.75 <= rms_b <= 1.3, rms_b
    assert rms_a > 3.0, rms_a


def test_budget_lists_type_a_and_each_source_and_round_trips():
    rng = np.random.default_rng(3)
    sim = static_on(preset("static-12", rng), rng, dwell_s=10.0)  # level: the reading confirms the spec
    result = calibrate_static(sim.run)
    budget = result.uncertainty_budget
    gamma_y = budget.parameters["gamma_y"]
    sources = {s.source: s for s in gamma_y.type_b}
    assert set(sources) == {"levelling dpsi", "levelling dtheta", "angle zero dlambda1", "angle zero dlambda2",
                            "angle sensors, each position"}
    assert sources["angle zero dlambda2"].sigma_arcmin == 2.0  # the zeros take the readings' 2' when not stated
    # Table 2's 2' as the sidecar states none; gamma_y follows dpsi one to one (seed eq. 6)
    assert sources["levelling dpsi"].sigma_arcmin == 2.0
    assert abs(sources["levelling dpsi"].sensitivity) == pytest.approx(1.0, abs=0.15)
    assert result.flat_sigma()["gamma_y"] == pytest.approx(gamma_y.combined)
    assert gamma_y.combined > 2 * gamma_y.type_a
    back = CalibrationResult.from_json(json.loads(json.dumps(result.to_json())))
    assert back.uncertainty_budget == budget
    old = result.to_json()
    del old["uncertainty_budget"]
    assert CalibrationResult.from_json(old).uncertainty_budget is None


def test_the_sidecar_s_stand_accuracy_scales_the_type_b_part():
    rng = np.random.default_rng(4)
    config = preset("static-12", rng)
    fine = calibrate_static(static_on(config, np.random.default_rng(4),
                                      stand_accuracy=StandAccuracy(0.5, 0.5, stated=True)).run)
    coarse = calibrate_static(static_on(config, np.random.default_rng(4),
                                        stand_accuracy=StandAccuracy(1.0, 1.0, stated=True)).run)
    for name in ("W0_x", "gamma_y"):
        b_fine = [s.contribution for s in fine.uncertainty_budget.parameters[name].type_b]
        b_coarse = [s.contribution for s in coarse.uncertainty_budget.parameters[name].type_b]
        assert b_coarse == pytest.approx([2 * b for b in b_fine], rel=1e-6)
    assert "stand_accuracy" in fine.uncertainty_budget.note


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_no_verdict_passes_where_the_truth_is_outside_U_on_the_misleveled_table5_stand(seed):
    """The headline: table5-like (dpsi -30', dtheta 40'), its static run at k = 2 against Table 2."""
    rng = np.random.default_rng(seed)
    sim = static_on(preset("table5-like", rng), rng)
    result = calibrate_static(sim.run)
    verdicts = {v.name: v for v in judge(result, sim.run.meta.nominal(), stand_requirements(),
                                         truth=sim.truth)}
    judged = [v for v in verdicts.values() if v.required is not None]
    assert len(judged) == 12
    for v in judged:
        if v.status is RequirementStatus.PASS:
            assert v.truth_inside, (v.name, v.error, v.expanded)
    # the level reading (dpsi - dlambda2 = -30') shows the stand beyond Table 2's 2': that bounds the levelling
    assert "30.0' off level" in result.uncertainty_budget.note or "29." in result.uncertainty_budget.note
    # the cases of the issue: W0_x about -11.7 mg and gamma_y about -33' off; they do not pass
    assert verdicts["W0_x"].error == pytest.approx(-11.7, abs=1.0)
    assert verdicts["gamma_y"].error == pytest.approx(-33.0, abs=2.0)
    assert verdicts["W0_x"].status is RequirementStatus.FAIL and verdicts["gamma_y"].status is RequirementStatus.FAIL


@pytest.fixture(scope="module")
def misleveled_stand():
    """One triad on a stand misleveled 30'/-20' with sensor offsets 4'/6': a dynamic and a static run."""
    rng = np.random.default_rng(11)
    config = preset("table4-exp1-offsets", rng)
    dynamic = calibrate_dynamic(simulate(config, rng).run)
    static = static_on(config, rng)
    return dynamic, static


def test_static_corrected_by_the_dynamic_levelling_meets_the_truth(misleveled_stand):
    dynamic, static = misleveled_stand
    correction = StandCorrection.from_result(dynamic)
    corrected = calibrate_static(static.run, correction=correction)
    plain = calibrate_static(static.run)
    nominal, truth = static.run.meta.nominal(), static.truth.flat()
    for result, w0_limit, angle_limit in ((corrected, 0.2, 1.5), (plain, None, None)):
        w0 = [abs(deviation(n, result.flat()[n], nominal) - deviation(n, truth[n], nominal))
              for n in ("W0_x", "W0_y", "W0_z")]
        angles = [abs(result.flat()[n] - truth[n]) for n in MISALIGNMENT_NAMES]
        if w0_limit is None:  # uncorrected, the stand's errors show (seed eq. 6)
            assert max(w0) > 3.0 and max(angles) > 15.0
        else:
            assert max(w0) <= w0_limit and max(angles) <= angle_limit, (w0, angles)
    # the dynamic run's covariance is in the corrected uncertainty, and the levelling sources are replaced
    sources = {s.source for s in corrected.uncertainty_budget.parameters["gamma_y"].type_b}
    assert any("delta_psi from the dynamic run" in s for s in sources) and "levelling dpsi" not in sources
    assert corrected.flat_sigma()["gamma_y"] < plain.flat_sigma()["gamma_y"]
    assert corrected.extra["levelling_from"]["stand_arcmin"]["delta_psi"] == pytest.approx(30.0, abs=1.0)


def test_the_correction_takes_only_a_dynamic_result_with_separable_levelling(misleveled_stand):
    dynamic, static = misleveled_stand
    with pytest.raises(LevellingSourceError, match="static result"):
        StandCorrection.from_result(calibrate_static(static.run))
    flat_stand = replace(dynamic.values, stand={**dynamic.values.stand, "delta_lambda2_arcmin": None})
    with pytest.raises(LevellingSourceError, match="did not separate"):
        StandCorrection.from_result(replace(dynamic, values=flat_stand))


def test_a_budget_of_type_a_only_for_the_methods_that_need_no_stand_spec():
    budget = UncertaintyBudget.type_a_only({"K_x": 0.1, "alpha_y": None}, "scalar")
    assert budget.combined() == {"K_x": 0.1} and budget.sources() == []
