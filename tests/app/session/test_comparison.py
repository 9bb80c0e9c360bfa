"""Pass/fail, the Table 5 rows and the dR check, on results built from known numbers."""
from dataclasses import replace

import pytest

from triadcal.app.session.comparison import comparison_rows, judge, lever_arm_check
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.requirements import RequirementStatus, stand_requirements
from triadcal.estimator.results import CalibrationResult, ParameterSet
from triadcal.estimator.verdict import overall

ANGLES = ("alpha_x", "alpha_y", "beta_x", "beta_z", "gamma_y", "gamma_z")


def result(method, K=(174.0, 174.0, 174.0), W0=(1500.0, 1500.0, 1500.0), dR=None, sK=0.01, sW0=0.05, sA=1.0,
           sR=0.5):
    values = ParameterSet(K, W0, {n: 10.0 for n in ANGLES}, None,
                          {"delta_psi_arcmin": 1.0, "delta_theta_c_arcmin": 2.0, "delta_lambda2_arcmin": 0.0},
                          dR)
    sigma = ParameterSet((sK,) * 3, (sW0,) * 3, {n: sA for n in ANGLES}, None,
                         {"delta_psi_arcmin": 0.2, "delta_theta_c_arcmin": 0.2, "delta_lambda2_arcmin": 0.5},
                         None if dR is None else (sR,) * 3)
    return CalibrationResult(method, values, sigma, 100.0, 1000)


def test_pass_and_fail_follow_the_requirement_in_report_units():
    requirement = stand_requirements(10.0, 2.0, 75.0)  # 0.58 mg, 0.0116 %, 4', 3.3 mm
    # At k = 2: U(W0) = 2 x 0.05 mV / 174 mV/g = 0.57 mg: pass; U(K) = 2 x 0.05 mV/g = 0.057 %: fail.
    verdicts = {v.name: v for v in judge(result("dynamic", sK=0.05, dR=(1.0, 2.0, 3.0)), Nominal(), requirement)}
    assert verdicts["W0_x"].sigma == pytest.approx(0.05 / 174 * 1e3)
    assert verdicts["W0_x"].status is RequirementStatus.PASS
    assert verdicts["K_x"].sigma == pytest.approx(0.05 / 174 * 100)
    assert verdicts["K_x"].status is RequirementStatus.FAIL
    assert verdicts["alpha_x"].status is RequirementStatus.PASS and verdicts["dR_x"].status is RequirementStatus.PASS
    assert verdicts["delta_psi"].status == "-"  # the stand's errors have no requirement
    assert overall(list(verdicts.values())) == RequirementStatus.FAIL
    assert overall(judge(result("dynamic", dR=(1.0, 2.0, 3.0)), Nominal(), requirement)) == RequirementStatus.PASS


def test_deviation_units_from_nominal():
    verdicts = {v.name: v for v in judge(result("static", K=(175.74, 174.0, 174.0), W0=(1501.74, 1500, 1500)),
                                         Nominal(), stand_requirements())}
    assert verdicts["K_x"].value == pytest.approx(1.0)      # %
    assert verdicts["W0_x"].value == pytest.approx(10.0)    # mg: 1.74 mV at 174 mV/g


def test_table5_rows_absolute_values_and_difference():
    static = result("static", K=(171.5, 175.8, 174.7), W0=(1504.2, 1500.2, 1495.5))
    dynamic = result("dynamic", K=(171.5, 175.7, 174.7), W0=(1504.2, 1504.3, 1504.3), dR=(-9.0, 15.0, 2.0))
    rows = {r.name: r for r in comparison_rows({"static": static, "dynamic": dynamic}, ("static", "dynamic"))}
    assert rows["K_y"].unit == "mV/g" and rows["K_y"].difference == pytest.approx(-0.1)
    assert rows["W0_z"].difference == pytest.approx(8.8)
    assert rows["dR_x"].values == {"static": None, "dynamic": -9.0} and rows["dR_x"].difference is None
    assert "offset_ms" not in rows                   # neither result has the two clocks


def test_the_dynamic_results_two_clocks_are_shown_with_their_sigma():
    dynamic = result("dynamic", dR=(1.0, 2.0, 3.0))
    dynamic = CalibrationResult("dynamic", replace(dynamic.values, timing={"offset_ms": 8.1, "drift_ppm": -61.0}),
                                replace(dynamic.sigma, timing={"offset_ms": 0.14, "drift_ppm": 2.2}), 100.0, 1000)
    rows = {r.name: r for r in comparison_rows({"static": result("static"), "dynamic": dynamic},
                                               ("static", "dynamic"))}
    assert (rows["offset_ms"].label, rows["offset_ms"].unit) == ("angle offset", "ms")
    assert rows["drift_ppm"].values == {"static": None, "dynamic": -61.0} and rows["drift_ppm"].sigmas["dynamic"] == 2.2
    verdicts = {v.name: v for v in judge(dynamic, Nominal(), stand_requirements())}
    assert verdicts["offset_ms"].value == 8.1 and verdicts["offset_ms"].required is None   # no requirement on them


def test_lever_arm_check_against_a_known_offset():
    dynamic = result("dynamic", dR=(-9.0, 15.0, 2.0), sR=0.5)
    # Seed ch. 4: the chips sit at (dH, dW, dL) = (7, -15, 4) mm, so dR = (-7, 15, -4); agreement within 3.3 mm
    # fails on z (the sign the METHOD page says does not fit) and passes when z is taken as +4.
    assert not lever_arm_check(dynamic, (-7.0, 15.0, -4.0), 3.3).passed
    check = lever_arm_check(dynamic, (-7.0, 15.0, 4.0), 3.3)
    assert check.passed and check.differences_mm == pytest.approx((-2.0, 0.0, -2.0))
    # A noisy estimate is not failed for its own noise: 3 sigma widens the tolerance.
    assert lever_arm_check(result("dynamic", dR=(-9.0, 15.0, 2.0), sR=3.0), (-7.0, 15.0, -4.0), 3.3).passed
    assert lever_arm_check(result("static"), (-7.0, 15.0, -4.0), 3.3) is None
    assert lever_arm_check(dynamic, None, 3.3) is None
