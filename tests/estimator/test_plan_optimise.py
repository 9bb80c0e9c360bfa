"""The shortest-plan search: requirements, time to meet, limits and trajectories."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.crlb import cramer_rao
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.plan_optimise import (
    PlanCancelled,
    PlanError,
    bound_along_run,
    optimise_plan,
    parse_requirements,
    requirement_ratios,
    time_to_meet,
)
from triadcal.estimator.simulate import preset
from triadcal.estimator.trajectory import HarmonicLaw, peak_rate_and_acceleration
from triadcal.estimator.trajectory_file import load_trajectory

TABLE2_WITHOUT_DK = "W0=0.6mg,angles=4arcmin,dR=3.5mm"


@pytest.fixture(scope="module")
def config():
    return preset("table4-exp1", None)


def test_requirements_parse_groups_units_and_single_parameters():
    reqs = parse_requirements("W0=0.6mg, K=120ppm,angles=4arcmin,dR=3.5mm,delta_psi=30arcsec")
    by_label = {r.label: r for r in reqs}
    assert by_label["W0"].names == ("W0_x", "W0_y", "W0_z") and by_label["W0"].limit == 0.6
    assert by_label["K"].unit == "%" and by_label["K"].limit == pytest.approx(0.012)
    assert len(by_label["angles"].names) == 6
    assert by_label["delta_psi"].names == ("delta_psi",) and by_label["delta_psi"].limit == pytest.approx(0.5)


@pytest.mark.parametrize("text, fragment", [
    ("W0=0.6", "expected NAME=VALUEUNIT"),
    ("bias=0.6mg", "unknown name 'bias'"),
    ("W0=0.6furlong", "unknown unit 'furlong'"),
    ("dR=3arcmin", "dR is given in mm"),
    ("", "no requirement"),
])
def test_bad_requirements_name_the_problem(text, fragment):
    with pytest.raises(PlanError, match=fragment):
        parse_requirements(text)


def test_time_to_meet_is_the_first_time_the_bound_meets_the_requirement(config):
    reqs = parse_requirements(TABLE2_WITHOUT_DK)
    oscillation_s, _ = time_to_meet(config, reqs, 3.0, max_oscillation_s=90.0)
    assert 30.0 < oscillation_s < 90.0
    law = config.trajectory

    def worst(osc):  # at the full sample rate, independently of the decimated search
        bound = cramer_rao(replace(config, trajectory=replace(law, oscillation_s=osc)))
        return max(requirement_ratios(bound, reqs, 3.0).values())

    assert worst(oscillation_s) <= 1.0 + 1e-3
    assert worst(oscillation_s - 0.5) > 1.0 - 1e-3


def test_time_to_meet_says_when_a_requirement_is_out_of_reach(config):
    # METHOD.md section 7: dK = 0.012 % is reachable at about 1 sigma only.
    oscillation_s, reached = time_to_meet(config, parse_requirements("K=0.012%"), 3.0, max_oscillation_s=90.0)
    assert oscillation_s is None
    assert max(requirement_ratios(reached, parse_requirements("K=0.012%"), 3.0).values()) > 2.0


def test_bound_along_run_decreases_with_time(config):
    run = bound_along_run(config)
    sigmas = np.array([run.bound(k).sigma["dR_x"] for k in range(40, len(run.ends_s), 20)])
    assert np.all(np.diff(sigmas) <= 0)


def test_optimiser_respects_the_limits_and_beats_the_seed_law_by_the_bound(config):
    reqs = parse_requirements(TABLE2_WITHOUT_DK)
    limits = StandLimits(75.4 * DEG, 25.1 * DEG, lambda1_range_rad=None, lambda2_range_rad=(-100 * DEG, 100 * DEG))
    assert limits.violations(HarmonicLaw()) == []
    seed_osc, _ = time_to_meet(config, reqs, 3.0, max_oscillation_s=60.0)
    best = optimise_plan(config, reqs, 3.0, limits, max_oscillation_s=60.0, rng=np.random.default_rng(1),
                         max_iterations=3, population=5)
    assert limits.violations(best.law) == []
    rate, acc = peak_rate_and_acceleration(best.law)
    assert rate <= 75.4 * DEG * (1 + 1e-6) and acc <= 25.1 * DEG * (1 + 1e-6)
    assert best.law.A2_rad <= 100 * DEG
    assert best.met and best.binding in best.ratios
    assert max(best.ratios.values()) <= 1.0
    assert best.law.duration_s < HarmonicLaw().still_s + seed_osc
    # the claim holds at the full sample rate too
    bound = cramer_rao(replace(config, trajectory=best.law))
    assert max(requirement_ratios(bound, reqs, 3.0).values()) <= 1.0 + 1e-3


def test_optimiser_reports_the_best_it_reaches_when_nothing_meets(config):
    reqs = parse_requirements("K=0.012%")
    best = optimise_plan(config, reqs, 3.0, StandLimits(75.4 * DEG, 25.1 * DEG), max_oscillation_s=30.0,
                         rng=np.random.default_rng(2), max_iterations=2, population=4)
    assert not best.met
    assert best.binding.startswith("K_") and best.ratios[best.binding] > 1.0
    assert best.law.oscillation_s == 30.0


def test_optimiser_reports_each_step_of_its_work_up_to_the_last(config):
    calls = []
    optimise_plan(config, parse_requirements(TABLE2_WITHOUT_DK), 3.0, StandLimits(75.4 * DEG, 25.1 * DEG),
                  max_oscillation_s=30.0, rng=np.random.default_rng(2), max_iterations=2, population=4,
                  progress=lambda step, steps: calls.append((step, steps)))
    steps = {total for _, total in calls}
    assert len(steps) == 1  # the total is known from the start
    done = [step for step, _ in calls]
    assert np.all(np.diff(done) == 1) and done[0] == 1  # monotone, one step per candidate motion
    assert done[-1] == steps.pop()  # reaches the whole: the last step is the final full-rate bound


def test_optimiser_cancelled_stops_at_once_and_says_so(config):
    calls = []
    with pytest.raises(PlanCancelled, match="cancelled after 10 of"):
        optimise_plan(config, parse_requirements(TABLE2_WITHOUT_DK), 3.0, StandLimits(75.4 * DEG, 25.1 * DEG),
                      max_oscillation_s=30.0, rng=np.random.default_rng(2), max_iterations=50, population=3,
                      progress=lambda step, steps: calls.append((step, steps)),
                      should_stop=lambda: len(calls) >= 10)
    assert len(calls) == 10 and calls[-1][0] < calls[-1][1] / 50  # not one candidate more, far from the end


@pytest.mark.parametrize("name, confidence", [("shortest-table2-3sigma", 3.0),
                                              ("shortest-table2-3sigma-margin10", 3.3)])
def test_shipped_shortest_trajectories_meet_table2_without_dk_in_45_s_of_oscillation(config, name, confidence):
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "resources" / "trajectories" / f"{name}.json"
    law = load_trajectory(path)
    assert law.oscillation_s <= 45.0
    assert StandLimits(75.4 * DEG, 25.1 * DEG).violations(law) == []
    bound = cramer_rao(replace(config, trajectory=law))
    assert max(requirement_ratios(bound, parse_requirements(TABLE2_WITHOUT_DK), confidence).values()) <= 1.0 + 1e-3
