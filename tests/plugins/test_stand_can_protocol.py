"""The CAN stand's frames: round trips, trajectories and limits as parameters, random frames."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.api import ProtocolError, StandLimits, StandState
from triadcal.plugins.stand_can import protocol as p

NODE = 0x10


def test_identifiers_are_function_code_plus_node():
    assert p.encode_angle(NODE, 0, 1, 0.0).arbitration_id == 0x190
    assert p.encode_angle(NODE, 1, 1, 0.0).arbitration_id == 0x290
    assert p.encode_heartbeat(NODE, StandState.IDLE).arbitration_id == 0x710
    assert p.encode_command(NODE, p.OP_STOP).arbitration_id == 0x210
    with pytest.raises(ValueError, match="1..127"):
        p.check_node(0)


def test_frames_round_trip():
    half = p.decode(NODE, p.encode_angle(NODE, 0, 70000, -1935.12345, StandState.RUNNING, 2))
    assert (half.axis, half.seq, half.state, half.fault) == (0, 70000 % 65536, StandState.RUNNING, 2)
    assert half.angle_deg == pytest.approx(-1935.12345, abs=5e-6)
    assert p.decode(NODE, p.encode_command(NODE, p.OP_STREAM, 200)) == p.Command(p.OP_STREAM, 200)
    reply = p.decode(NODE, p.encode_command_reply(NODE, p.OP_STREAM, 0, 5e6 + 0.123456))
    assert reply.t0_s == pytest.approx(5e6 + 0.123456, abs=1e-6)  # 48 bits of microseconds
    assert p.decode(NODE, p.encode_param(NODE, 0x10, 3, -7, read=True)) == p.Param(0x10, 3, True, -7)
    assert p.decode(NODE, p.encode_param_reply(NODE, 0x40, 6, 0x03, 9)) == p.ParamReply(0x40, 6, 3, 9)
    assert p.decode(NODE, p.encode_heartbeat(NODE, StandState.FAULT, 4)) == p.Heartbeat(StandState.FAULT, 4)
    assert p.decode(NODE, p.encode_emergency(NODE, 1)) == p.Emergency(1)


def test_malformed_frames_raise_protocol_error():
    with pytest.raises(ProtocolError, match="7 data bytes"):
        p.decode(NODE, p.CanFrame(0x190, bytes(7)))
    with pytest.raises(ProtocolError, match="not a frame of node"):
        p.decode(NODE, p.CanFrame(0x123, bytes(8)))
    with pytest.raises(ProtocolError, match="state code 9"):
        p.decode(NODE, p.CanFrame(0x710, bytes([9]) + bytes(7)))


@pytest.mark.parametrize("trajectory", [HarmonicLaw(), StaticPlan.standard(24, dwell_s=3.0, move_s=2.0),
                                        HarmonicLaw(100 * DEG, 20.0, 30 * DEG, 7.5, 1.0, 20.0, 3.0)])
def test_trajectories_as_parameters_round_trip(trajectory):
    op, writes = p.trajectory_params(trajectory)
    back = p.trajectory_from_params(op, {(i, s): v for i, s, v in writes})
    t = np.linspace(0, trajectory.duration_s, 1001)
    assert back.duration_s == pytest.approx(trajectory.duration_s, abs=1e-6)
    np.testing.assert_allclose(back.evaluate(t).angle, trajectory.evaluate(t).angle, atol=np.radians(2e-6) * 1000)


def test_incomplete_trajectory_parameters():
    op, writes = p.trajectory_params(HarmonicLaw())
    with pytest.raises(ProtocolError, match="0x10.6 not set"):
        p.trajectory_from_params(op, {(i, s): v for i, s, v in writes[:-1]})


def test_a_value_too_large_for_its_field():
    with pytest.raises(ProtocolError, match="32-bit"):
        p.trajectory_params(StaticPlan(((0.0, 0.0),), dwell_s=3000.0, move_s=1.0))


@pytest.mark.parametrize("limits", [StandLimits(1.5, 2.0), StandLimits(1.2, 0.8, (-np.pi, np.pi), (-0.5, 2.0))])
def test_limits_round_trip(limits):
    back = p.limits_from_params(p.limits_params(limits))
    assert back.peak_rate_rad_s == pytest.approx(limits.peak_rate_rad_s, rel=1e-6)
    assert back.peak_acc_rad_s2 == pytest.approx(limits.peak_acc_rad_s2, rel=1e-6)
    assert (back.lambda2_range_rad is None) == (limits.lambda2_range_rad is None)
    if limits.lambda2_range_rad:
        np.testing.assert_allclose(back.lambda2_range_rad, limits.lambda2_range_rad, atol=1e-7)


@settings(max_examples=500, deadline=200)
@given(st.integers(0, 0x7FF), st.binary(max_size=8))
def test_random_frames_raise_only_protocol_error(arbitration_id, data):
    try:
        p.decode(NODE, p.CanFrame(arbitration_id, data))
    except ProtocolError:
        pass


@settings(max_examples=300, deadline=200)
@given(st.sampled_from([p.OP_RUN_HARMONIC, p.OP_RUN_PLAN, p.OP_STOP]),
       st.dictionaries(st.tuples(st.sampled_from([0x10, 0x20, 0x21]), st.integers(0, 8)),
                       st.integers(-2**31, 2**31 - 1), max_size=20))
def test_random_parameter_tables_raise_only_protocol_error(op, params):
    try:
        p.trajectory_from_params(op, params)
    except ProtocolError:
        pass
