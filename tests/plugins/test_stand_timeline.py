"""The stand's motion planner that the simulated stand and the emulators' stand share."""
import numpy as np
import pytest

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import LimitError, StandLimits, StandState
from triadcal.plugins.emulation.rig import EmulatedStand, Rejected
from triadcal.plugins.kinematics import StandTimeline, smooth_move

LIMITS = StandLimits(peak_rate_rad_s=90 * DEG, peak_acc_rad_s2=120 * DEG)


def test_a_smooth_move_reaches_its_peak_rate_or_acceleration_without_exceeding_either():
    move = smooth_move((0.0, 0.0), (120 * DEG, -30 * DEG), LIMITS)
    motion = move.evaluate(np.linspace(0.0, move.duration_s, 20001))
    peak_rate, peak_acc = np.abs(motion.rate).max(), np.abs(motion.acc).max()
    assert peak_rate <= LIMITS.peak_rate_rad_s * (1 + 1e-6) and peak_acc <= LIMITS.peak_acc_rad_s2 * (1 + 1e-6)
    assert max(peak_rate / LIMITS.peak_rate_rad_s, peak_acc / LIMITS.peak_acc_rad_s2) > 0.999  # no slower than needed
    np.testing.assert_allclose(motion.angle[-1], (120 * DEG, -30 * DEG), atol=1e-12)


def test_a_stop_cancels_the_trajectory_queued_behind_the_move_to_its_start():
    timeline = StandTimeline(0.0)
    start = (90 * DEG, 0.0)
    arrival = timeline.move_to(1.0, start, LIMITS)
    timeline.run_trajectory(arrival, HarmonicLaw(), LIMITS)
    assert timeline.state(arrival - 0.01) == StandState.MOVING
    assert timeline.state(arrival + 0.01) == StandState.RUNNING
    halfway = (1.0 + arrival) / 2
    where = timeline.position(halfway)
    timeline.stop(halfway)
    assert timeline.state(arrival + 0.01) == StandState.IDLE
    for t in (halfway, arrival, arrival + 50.0):  # it brakes where it was and stays there
        assert timeline.position(t) == pytest.approx(where, abs=1e-12)
    assert where == pytest.approx((45 * DEG, 0.0), abs=1e-9)  # a quintic is symmetric about its middle


def test_the_emulated_stand_moves_to_a_trajectory_start_before_running_it():
    stand = EmulatedStand(StandTimeline(0.0), LIMITS)
    trajectory = HarmonicLaw(A1_rad=0.0, A2_rad=0.0)
    first = trajectory.evaluate(np.zeros(1)).angle[0]
    stand.move_to(0.0, (first[0] + 60 * DEG, first[1]))
    total = stand.run_trajectory(10.0, trajectory)
    move_s = total - trajectory.duration_s
    assert move_s == pytest.approx(smooth_move((first[0] + 60 * DEG, first[1]), first, LIMITS).duration_s)
    assert stand.state(10.0 + move_s / 2) == StandState.MOVING
    assert stand.state(10.0 + move_s + 1.0) == StandState.RUNNING
    assert stand.state(10.0 + total + 0.01) == StandState.IDLE
    assert stand.timeline.position(10.0 + move_s) == pytest.approx(tuple(first), abs=1e-12)


def test_the_emulated_stand_refuses_what_its_limits_forbid():
    stand = EmulatedStand(StandTimeline(0.0), StandLimits(90 * DEG, 120 * DEG, None, (-10 * DEG, 10 * DEG)))
    with pytest.raises(Rejected, match="lambda2") as refused:
        stand.move_to(0.0, (0.0, 20 * DEG))
    assert refused.value.kind == "range"
    with pytest.raises(LimitError):  # the planner itself checks the target as well
        smooth_move((0.0, 0.0), (0.0, 20 * DEG), stand.limits)
    stand.inject_fault(1.0, "F02")
    assert stand.state(1.0) == StandState.FAULT
    with pytest.raises(Rejected, match="fault F02 active"):
        stand.move_to(2.0, (0.0, 0.0))


def test_the_motion_is_final_only_where_the_next_set_points_are_known():
    from triadcal.plugins.kinematics import SetpointTrack

    timeline = StandTimeline(0.0)
    assert timeline.final_until(5.0) == 5.0  # a planned motion is known for good
    track = SetpointTrack(1.0, 0.1, (0.0, 0.0))
    timeline.follow(1.0, track)
    for k in range(1, 6):
        track.append(k, (0.01 * k**2, 0.0))
    before = timeline.evaluate(np.array([1.2, 1.3])).acc.copy()
    assert timeline.final_until(5.0) == pytest.approx(1.4)  # up to the last set-point but one
    track.append(6, (0.36, 0.0))
    assert timeline.evaluate(np.array([1.2, 1.3])).acc == pytest.approx(before)  # a later set-point changes nothing
    assert timeline.evaluate(np.array([1.2])).acc[0, 0] == pytest.approx(2.0)  # the parabola's 0.02 / 0.01
