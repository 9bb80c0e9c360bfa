"""The conformance suite of a Stand: limits and status, a trajectory's readings on the
context's clock, the stop that brings it to rest in the time its plugin states, and the
error a dropped link ends the stream with."""
from __future__ import annotations

import math

import numpy as np
import pytest

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw, Trajectory
from triadcal.plugins.api import AngleBlock, LimitError, Stand, StandLimits, StandState, StandStatus

from .conformance import StreamConformance
from .harness import Connection, collect, wait_until

IN_MOTION = (StandState.MOVING, StandState.RUNNING)


class StandConformance(StreamConformance):
    """Subclass it with plugin_name, plugin, device_name and the fixture `connection`; override
    what your stand states:

    trajectory: the motion the tests run (within the stand's limits).
    stop_within_s: context seconds from stop() until the stand is at rest.
    hold_tolerance_rad: how much the readings of a stand at rest spread (noise, quantum).
    and what StreamConformance lists.
    """

    kind = "stand"
    trajectory: Trajectory = HarmonicLaw(A1_rad=30 * DEG, T1_s=10.0, A2_rad=20 * DEG, T2_s=6.0, still_s=0.5,
                                         oscillation_s=30.0, ramp_s=2.0)
    stop_within_s = 1.0
    hold_s = 1.0  # how long after that the stand is watched holding still
    hold_tolerance_rad = 0.1 * DEG
    readings = 20

    def trajectory_for(self, stand: Stand) -> Trajectory:
        """The trajectory to run on this stand (a replay stand can only run its recording)."""
        return self.trajectory

    def collect(self, connection: Connection, stand: Stand, predicate):
        """(t, angles, lost) of readings until predicate(t, angles), each block checked against the API."""
        def read() -> AngleBlock:
            block = stand.read_angles()
            assert isinstance(block, AngleBlock) and block.angles_rad.shape == (len(block.t_s), 2)
            assert block.lost >= 0
            return block

        return collect(read, predicate, connection.timeout_s, connection.poll_s)

    def go_to(self, connection: Connection, stand: Stand, position) -> None:
        """Moves there and waits until the move is over, reading meanwhile (which advances an instant clock)."""
        stand.move_to(float(position[0]), float(position[1]))

        def arrived():
            stand.read_angles()
            return stand.status().state != StandState.MOVING

        wait_until(arrived, connection.timeout_s, "the end of the move", connection.poll_s)

    def start_trajectory(self, connection: Connection, stand: Stand) -> None:
        trajectory = self.trajectory_for(stand)
        problems = stand.limits.violations(trajectory)
        assert not problems, (f"the suite's trajectory is beyond this stand's limits ({'; '.join(problems)}): "
                              "set `trajectory`")
        self.go_to(connection, stand, trajectory.evaluate(np.zeros(1)).angle[0])
        stand.run_trajectory(trajectory)

    def test_it_states_its_limits_and_status_and_stops_at_rest(self, device):
        assert isinstance(device.limits, StandLimits) and isinstance(device.status(), StandStatus)
        device.stop()  # safe at any time: before any motion, and twice
        device.stop()
        assert device.status().state not in IN_MOTION

    def test_a_trajectory_streams_readings_with_increasing_stamps_on_the_context_clock(self, device, connection):
        self.start_trajectory(connection, device)
        t, angles, _ = self.collect(connection, device, lambda t, a: len(t) >= self.readings)
        assert np.all(np.isfinite(angles))
        self.check_stamps(connection, t)
        assert device.status().state == StandState.RUNNING

    def test_stop_brings_a_running_trajectory_to_rest_within_stop_within_s(self, device, connection):
        clock = connection.context.clock
        self.start_trajectory(connection, device)
        # The stand must be seen moving, or holding still afterwards proves nothing.
        self.collect(connection, device, lambda t, a: len(a) and np.ptp(a, axis=0).max() > 2 * self.hold_tolerance_rad)
        stopped_at = clock.now()
        device.stop()
        at_rest = stopped_at + self.stop_within_s + self.clock_tolerance_s  # on the readings' stamps
        t, angles, _ = self.collect(connection, device, lambda t, a: clock.now() > at_rest + self.hold_s)
        held = angles[t > at_rest]
        assert len(held) == 0 or np.ptp(held, axis=0).max() <= self.hold_tolerance_rad, \
            f"the stand still moves {self.stop_within_s} s after stop(): readings span {np.ptp(held, axis=0)} rad"
        assert device.status().state not in IN_MOTION

    def test_a_trajectory_beyond_the_peak_rate_is_refused_with_a_limit_error(self, device, connection):
        rate = device.limits.peak_rate_rad_s
        if not math.isfinite(rate):
            pytest.skip("this stand states no peak rate")
        period_s = 10.0
        too_fast = HarmonicLaw(A1_rad=2 * rate * period_s / (2 * math.pi), T1_s=period_s, A2_rad=0.0, T2_s=period_s,
                               still_s=0.0, oscillation_s=period_s, ramp_s=0.0)  # twice the peak rate
        self.go_to(connection, device, (0.0, 0.0))
        with pytest.raises(LimitError, match="peak rate"):
            device.run_trajectory(too_fast)

    def test_a_dropped_link_ends_the_stream_with_link_lost(self, device, connection):
        if connection.drop_link is None:
            pytest.skip("this connection cannot drop its link")
        self.collect(connection, device, lambda t, a: len(t) > 0)
        self.check_link_lost(connection, device, device.read_angles)
