"""The motion laws beyond one harmonic: derivatives, limits, the file round trip, the search across families."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.motion_laws import MultiHarmonicLaw, SegmentLaw
from triadcal.estimator.plan_optimise import bound_along_run, optimise_families, parse_requirements, winner
from triadcal.estimator.simulate import preset
from triadcal.estimator.trajectory_file import (
    TrajectoryFileError,
    load_trajectory,
    save_trajectory,
    trajectory_from_json,
)

LAWS = [
    MultiHarmonicLaw(((200 * DEG, 20.0, 0.0), (20 * DEG, 6.5, 0.4)), ((100 * DEG, 15.0, 0.2),), 1.0, 30.0, 8.0),
    SegmentLaw(((70 * DEG, 3.0), (0.0, 2.0), (-70 * DEG, 3.0)), ((40 * DEG, 5.0), (-20 * DEG, 1.0)),
               25 * DEG, 1.0, 30.0),
]


@pytest.mark.parametrize("law", LAWS, ids=["multiharmonic", "segments"])
def test_rates_and_accelerations_are_the_derivatives_of_the_angles(law):
    t = np.arange(0.0, law.duration_s, 1e-3)
    m = law.evaluate(t)
    np.testing.assert_allclose(np.gradient(m.angle, t, axis=0)[1:-1], m.rate[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(m.rate, t, axis=0)[1:-1], m.acc[1:-1], atol=2e-3)
    assert np.abs(np.diff(m.acc, axis=0)).max() < 1e-2  # continuous acceleration: no jumps between samples


def test_segment_turns_take_the_stated_acceleration_and_hold_the_rates():
    law = LAWS[1]
    m = law.evaluate(np.arange(0.0, law.duration_s, 1e-3))
    assert np.degrees(np.abs(m.acc).max()) == pytest.approx(25.0, rel=1e-4)
    assert np.degrees(np.abs(m.rate[:, 0]).max()) == pytest.approx(70.0, rel=1e-9)
    assert np.all(m.rate[-100:] == 0.0)  # at rest after the last segment


@pytest.mark.parametrize("law", LAWS, ids=["multiharmonic", "segments"])
def test_the_limits_check_refuses_a_law_beyond_the_stand_in_one_line(law):
    problems = StandLimits(50 * DEG, 300 * DEG).violations(law)
    assert len(problems) == 1 and "peak rate" in problems[0] and "\n" not in problems[0]
    assert StandLimits(300 * DEG, 300 * DEG).violations(law) == []


@pytest.mark.parametrize("law", LAWS, ids=["multiharmonic", "segments"])
def test_the_file_round_trip_gives_the_same_motion(tmp_path, law):
    save_trajectory(tmp_path / "law.json", law, name="test")
    back = load_trajectory(tmp_path / "law.json")
    t = np.linspace(0, law.duration_s, 2000)
    assert type(back) is type(law)
    for a, b in zip(("angle", "rate", "acc"), ("angle", "rate", "acc")):
        np.testing.assert_allclose(getattr(back.evaluate(t), a), getattr(law.evaluate(t), b), atol=1e-12)


@pytest.mark.parametrize("doc, fragment", [
    ({"law": "segments", "segments1": [[10, -1]], "segments2": [], "acc_deg_s2": 5, "still_s": 0, "motion_s": 9},
     "key 'segments1'"),
    ({"law": "segments", "segments1": [], "segments2": [], "acc_deg_s2": 0, "still_s": 0, "motion_s": 9},
     "key 'acc_deg_s2'"),
    ({"law": "multiharmonic", "harmonics1": [[10, 0, 0]], "harmonics2": [], "still_s": 0, "motion_s": 9,
      "ramp_s": 1}, "period"),
])
def test_bad_laws_name_the_key(doc, fragment):
    with pytest.raises(TrajectoryFileError, match=fragment):
        trajectory_from_json({"format": "triadcal-motion-profile/1", **doc}, "p.json")


def test_the_winner_meets_the_requirement_by_the_crlb_within_the_limits():
    config = preset("table4-exp1", np.random.default_rng(0))
    limits = StandLimits(75.4 * DEG, 25.1 * DEG)
    steps = []
    results = optimise_families(config, parse_requirements("W0=1.5mg,angles=10arcmin"), 3.0, limits,
                                max_motion_s=20.0, max_iterations=2, population=4,
                                progress=lambda done, total: steps.append((done, total)))
    assert [r.family for r in results] == ["harmonic", "multi-harmonic", "segments"]
    best = winner(results)
    assert best.best.met and max(best.best.ratios.values()) <= 1.0  # the full-rate CRLB
    assert limits.violations(best.best.law) == []
    assert all(r.best.law.duration_s >= best.best.law.duration_s for r in results if r.best.met)
    assert steps[-1][0] == steps[-1][1] and all(a <= b for (a, _), (b, _) in zip(steps, steps[1:]))


def test_the_crossing_is_never_before_the_first_end_a_cut_may_take():
    # a loose requirement is met from the first end on; a law may only be cut after its start (10 s)
    config = preset("table4-exp1", np.random.default_rng(0))
    run = bound_along_run(replace(config, trajectory=LAWS[1]), step_s=0.5, evaluation_rate_hz=25.0)
    loose = parse_requirements("W0=50mg")
    assert run.crossing_s(loose, 3.0, after_s=10.0) == pytest.approx(10.0)
    assert run.crossing_s(parse_requirements("W0=1e-6mg"), 3.0) is None

