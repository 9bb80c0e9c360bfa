"""The serial stand's line protocol on bytes: round trips, checksums, and random input."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import FunctionMotion, HarmonicLaw, StaticPlan
from triadcal.plugins.api import ProtocolError, StandLimits, StandState
from triadcal.plugins.line_framing import frame_line
from triadcal.plugins.stand_serial import protocol as p


@pytest.mark.parametrize("line, reason", [(b"ID*0E\n", "does not match"), (b"ID\n", "checksum"),
                                          (b"I\xffD*0D\n", "ASCII"), (b"A" * 2000 + b"\n", "longer")])
def test_bad_lines_raise_protocol_error_naming_the_defect(line, reason):
    with pytest.raises(ProtocolError, match=reason):
        p.parse_stand_line(line)


def test_telemetry_round_trip():
    line = p.encode_telemetry(41, 12.345678, -311.123456, 89.5, StandState.RUNNING)
    assert line.startswith(b"A 41 12345678 -311.123456 89.500000 R*")
    message = p.parse_stand_line(line)
    assert message == p.Telemetry(41, 12.345678, (-311.123456, 89.5), StandState.RUNNING)


def test_replies_and_faults_round_trip():
    ok = p.parse_stand_line(p.encode_ok("MOVE", s=2.5))
    assert ok == p.Reply("MOVE", True, {"s": "2.5"})
    err = p.parse_stand_line(p.encode_err("HARM", "E11", "peak rate 90.0 deg/s exceeds * the limit"))
    assert (err.ok, err.code, err.message) == (False, "E11", "peak rate 90.0 deg/s exceeds x the limit")
    assert p.parse_stand_line(p.encode_fault("F02", "following error")) == p.FaultReport("F02", "following error")


@pytest.mark.parametrize("trajectory", [HarmonicLaw(), HarmonicLaw(200 * DEG, 20.0, 45 * DEG, 8.0, 2.0, 30.0, 5.0),
                                        StaticPlan.standard(24, dwell_s=5.0, move_s=2.0)])
def test_trajectories_serialise_into_commands_and_back(trajectory):
    name, args = p.parse_command(p.trajectory_command(trajectory))
    back = p.parse_trajectory(name, args)
    assert type(back) is type(trajectory)
    t = np.linspace(0, trajectory.duration_s, 2001)
    assert back.duration_s == pytest.approx(trajectory.duration_s, abs=1e-9)
    np.testing.assert_allclose(back.evaluate(t).angle, trajectory.evaluate(t).angle, atol=1e-10)


def test_a_trajectory_the_stand_cannot_run_is_refused():
    with pytest.raises(ProtocolError, match="FunctionMotion"):
        p.trajectory_command(FunctionMotion(lambda t: (t, t), 1.0))


@pytest.mark.parametrize("args, reason", [(["1", "2"], "7 arguments"),
                                          (["360", "0", "90", "12", "1", "1", "1"], "positive"),
                                          (["360", "30", "nan", "12", "1", "1", "1"], "not finite")])
def test_bad_harmonic_arguments(args, reason):
    with pytest.raises(ProtocolError, match=reason):
        p.parse_trajectory("HARM", args)


@pytest.mark.parametrize("limits", [StandLimits(1.5, 2.0), StandLimits(1.2, 0.8, (-np.pi, np.pi), (-0.5, 2.0))])
def test_limits_round_trip(limits):
    reply = p.parse_stand_line(p.encode_ok("LIMITS", **p.limits_fields(limits)))
    back = p.parse_limits(reply.fields)
    assert back.peak_rate_rad_s == pytest.approx(limits.peak_rate_rad_s)
    assert back.peak_acc_rad_s2 == pytest.approx(limits.peak_acc_rad_s2)
    ranges = zip((back.lambda1_range_rad, back.lambda2_range_rad), (limits.lambda1_range_rad, limits.lambda2_range_rad))
    for a, b in ranges:
        assert (a is None) == (b is None) and (a is None or np.allclose(a, b))


def test_status_round_trip_and_missing_fields():
    reply = p.parse_stand_line(p.encode_ok("STATUS", **p.status_fields(StandState.FAULT, (1.5, -2.25), "F02")))
    assert p.parse_status(reply.fields) == (StandState.FAULT, (1.5, -2.25), "F02")
    with pytest.raises(ProtocolError, match="lacks the field state"):
        p.parse_status({"l1": "0"})


# --- random input: only ProtocolError, never a hang ---

ascii_body = st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126, exclude_characters="*"), max_size=80)


@settings(max_examples=300, deadline=200)
@given(st.binary(max_size=200))
def test_random_bytes_raise_only_protocol_error(data):
    for parse in (p.parse_stand_line, p.parse_command):
        try:
            parse(data)
        except ProtocolError:
            pass


@settings(max_examples=300, deadline=200)
@given(ascii_body)
def test_random_bodies_with_a_valid_checksum_raise_only_protocol_error(body):
    line = frame_line(body)
    try:
        message = p.parse_stand_line(line)
    except ProtocolError:
        return
    assert isinstance(message, (p.Telemetry, p.Reply, p.FaultReport))
    for parse in (p.parse_limits, p.parse_status):
        if isinstance(message, p.Reply):
            try:
                parse(message.fields)
            except ProtocolError:
                pass


@settings(max_examples=300, deadline=200)
@given(st.sampled_from(["HARM", "PLAN"]), st.lists(st.text(alphabet="0123456789.,-+eE naif", max_size=12), max_size=10))
def test_random_trajectory_arguments_raise_only_protocol_error(name, args):
    try:
        p.parse_trajectory(name, args)
    except ProtocolError:
        pass
