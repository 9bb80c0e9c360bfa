"""Each failed verdict says why, from what its u is made of, and the fix it names would work."""
from dataclasses import replace

import numpy as np

from triadcal.app.session.verdict_reasons import ReasonContext, reasons, summary
from triadcal.estimator.crlb import cramer_rao
from triadcal.estimator.model import ARCMIN, StandErrors
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.plan_optimise import parse_requirements, time_to_meet
from triadcal.estimator.requirements import RequirementStatus, stand_requirements
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.estimator.uncertainty import StandAccuracy
from triadcal.estimator.verdict import Verdict, judge

REQUIREMENT = stand_requirements()  # Table 2: the 10 mg class, ±2 g
K = 2.0


def static_result(stand: StandErrors, accuracy: StandAccuracy, dwell_s=30.0):
    rng = np.random.default_rng(1)
    config = preset("static-12", rng)
    config = with_overrides(config, truth=replace(config.truth, stand=stand), stand_accuracy=accuracy,
                            trajectory=StaticPlan.standard(12, dwell_s=dwell_s))
    run = simulate(config, rng).run
    result = calibrate_static(run)
    return result, judge(result, Nominal(run.meta.K_nominal_mV_per_g, run.meta.W0_nominal_mV), REQUIREMENT, K), run


def test_a_stand_off_level_beyond_what_was_confirmed_is_named_with_its_fix():
    stand = StandErrors(dpsi=30 * ARCMIN, dtheta=-20 * ARCMIN)
    result, verdicts, run = static_result(stand, StandAccuracy(2.0, 0.1, stated=True))
    context = ReasonContext(run.meta.level_check, levelled_within_arcmin=2.0, dwell_s=30.0,
                            stand_levelling_arcmin=(30.1, -19.8))
    why = reasons("static", verdicts, result, context)
    failed = {v.name for v in verdicts if v.status == RequirementStatus.FAIL}
    assert failed == set(why) and {"W0_x", "gamma_y"} <= failed  # eq. 6: where levelling bites
    assert "found the stand off level by δψ +30.1′" in why["W0_x"].text
    assert "step 3 confirmed ±2′" in why["W0_x"].text and "corrected static" in why["W0_x"].text
    lines = summary(why)
    levelling = next(line for line in lines if "off level" in line)
    assert "dW0 x" in levelling and "γy" in levelling
    # The noise's reasons name one dwell for all they apply to: the longest.
    dwells = [r.seconds for r in why.values() if r.plan_time == "dwell"]
    assert sum("dwell about" in line for line in lines) == (1 if dwells else 0)
    if dwells:
        assert f"dwell about {max(dwells):.0f} s" in next(line for line in lines if "dwell about" in line)


def test_a_level_stand_fails_only_where_its_stated_angle_sensors_bite():
    # Long dwells: the noise's part (type A) below the angle sensors'.
    result, verdicts, run = static_result(StandErrors(), StandAccuracy(0.0, 2.0, stated=True), dwell_s=240.0)
    why = reasons("static", verdicts, result, ReasonContext(levelled_within_arcmin=0.0, dwell_s=240.0))
    assert why and all("angle sensors (±2′ stated)" in r.text for r in why.values())
    assert any("zeros of the stand's angle sensors" in r.text for r in why.values())  # W0_x: dlambda1 acts as dtheta


def test_the_noise_reason_asks_for_a_dwell_that_would_meet_the_requirement():
    """A perfect stand: u is type A alone, and it falls as 1/sqrt(dwell)."""
    result, verdicts, run = static_result(StandErrors(), StandAccuracy(0.0, 0.0, stated=True), dwell_s=8.0)
    why = reasons("static", verdicts, result, ReasonContext(dwell_s=8.0))
    assert why, "8 s dwells at 15 mg should miss dK"
    name, reason = next(iter(why.items()))
    assert reason.text.startswith("the outputs' noise: dwell about")
    dwell = float(reason.text.split("dwell about ")[1].split()[0])
    longer, verdicts, _ = static_result(StandErrors(), StandAccuracy(0.0, 0.0, stated=True), dwell_s=dwell)
    assert next(v for v in verdicts if v.name == name).status == RequirementStatus.PASS


def test_the_oscillation_a_dynamic_reason_names_is_above_the_planners_exact_one_and_near_it():
    requirement = stand_requirements(30.0, 2.0, 75.0)  # a 30 mg class: minutes at 200 Hz, not an hour
    rng = np.random.default_rng(0)
    short = HarmonicLaw(still_s=5.0, oscillation_s=60.0)
    config = with_overrides(preset("table4-exp1", rng), trajectory=short, sample_rate_hz=200.0)
    verdict = Verdict("K_z", "%", 0.0, cramer_rao(config).deviation_sigma("K_z"), requirement.required("K_z"), K)
    assert verdict.status == RequirementStatus.FAIL
    reason = reasons("dynamic", [verdict], None, ReasonContext(oscillation_s=60.0))["K_z"]
    assert "step 5" in reason.text and reason.plan_time == "oscillation"
    exact, _ = time_to_meet(config, parse_requirements(f"K_z={requirement.dK_percent:.6g}%"), K,
                            max_oscillation_s=3000.0)
    assert exact < reason.seconds < 1.35 * exact


def test_unobservable_parameters_say_which_step_would_make_them_observable():
    verdicts = [Verdict("gamma_y", "arcmin", None, None, 4.0, K)]
    assert "step 4" in reasons("static", verdicts, None, ReasonContext())["gamma_y"].text
    assert "orientation" in reasons("scalar", verdicts, None, ReasonContext())["gamma_y"].text
