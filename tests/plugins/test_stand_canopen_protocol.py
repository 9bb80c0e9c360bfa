"""The CANopen stand's CiA 301/402 pieces: states from statuswords, the process data, encoder
counts and the drives' limits; random bytes never raise anything but ProtocolError."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.estimator.model import DEG
from triadcal.plugins.api import ProtocolError
from triadcal.plugins.kinematics import SetpointTrack
from triadcal.plugins.stand_canopen import protocol as p

COUNTS = 2**20


def test_statuswords_show_the_cia402_states_and_the_problems_that_stop_the_stand():
    assert {p.drive_state(word) for word in p.STATUSWORDS.values()} == set(p.STATUSWORDS)
    assert all(p.drive_state(word) == name for name, word in p.STATUSWORDS.items())
    enabled = p.STATUSWORDS["operation enabled"]
    assert p.statusword_problem(enabled) is None
    assert p.statusword_problem(enabled | p.SW_FOLLOWING_ERROR) == "following error"
    assert "limit switch" in p.statusword_problem(enabled | p.SW_INTERNAL_LIMIT)
    assert p.statusword_problem(p.STATUSWORDS["fault"]) == "drive fault"
    assert p.digital_inputs_problem(p.DI_POSITIVE_LIMIT) == "positive limit switch"
    assert p.digital_inputs_problem(0) is None


def test_process_data_round_trip_and_wrong_lengths_are_protocol_errors():
    sample = p.DriveSample(-123456789, p.STATUSWORDS["operation enabled"])
    assert p.decode_tpdo(p.encode_tpdo(sample)) == sample
    setpoint = p.Setpoint(2**31 - 1, p.stamp_us(5000.123456))
    assert p.decode_rpdo(p.encode_rpdo(setpoint)) == setpoint
    assert p.unwrap_stamp(setpoint.stamp_us, 5000.1) == pytest.approx(5000.123456, abs=1e-9)  # 2^32 us wrapped
    assert p.sync_counter(p.encode_sync(241)) == 1 and p.sync_counter(b"") is None
    with pytest.raises(ProtocolError, match="TPDO1 has 8 data bytes"):
        p.decode_tpdo(bytes(8))
    with pytest.raises(ProtocolError, match="SYNC frame"):
        p.sync_counter(b"\x00")


def test_counts_and_radians_and_the_stands_limits_from_the_drives():
    assert p.to_counts(np.pi / 2, COUNTS) == COUNTS // 4
    assert p.to_rad(COUNTS // 4, COUNTS) == pytest.approx(np.pi / 2)
    with pytest.raises(ProtocolError, match="beyond the drive's 32-bit position"):
        p.to_counts(3000 * 2 * np.pi, COUNTS)
    free = p.AxisLimits(COUNTS // 4, COUNTS // 3, -(2**31), 2**31 - 1)
    ranged = p.AxisLimits(COUNTS // 8, COUNTS, -COUNTS // 4, COUNTS // 4)
    limits = p.stand_limits((free, ranged), (COUNTS, COUNTS))
    assert limits.peak_rate_rad_s == pytest.approx(45 * DEG)  # the slower axis
    assert limits.peak_acc_rad_s2 == pytest.approx(120 * DEG)
    assert limits.lambda1_range_rad is None
    assert limits.lambda2_range_rad == pytest.approx((-np.pi / 2, np.pi / 2))
    with pytest.raises(ProtocolError, match="empty software position limit"):
        p.stand_limits((free, p.AxisLimits(1, 1, 5, 5)), (COUNTS, COUNTS))
    with pytest.raises(ProtocolError, match="not positive"):
        p.counts_per_turn(0, 1)


def test_a_setpoint_track_follows_a_harmonic_with_its_rate_and_acceleration():
    omega, amplitude, h = 2 * np.pi / 10.0, 30 * DEG, 0.01
    track = SetpointTrack(0.0, h, (0.0, amplitude))
    for k in [*range(1, 500), *range(502, 2001)]:  # two cycles skipped: their set-points interpolated
        track.append(k, (amplitude * np.sin(omega * k * h), amplitude * np.cos(omega * k * h)))
    t = np.linspace(1.0, 19.0, 777)
    motion = track.evaluate(t)
    assert np.abs(motion.angle[:, 0] - amplitude * np.sin(omega * t)).max() < 1e-5  # the skipped cycles' chord
    t = t[np.abs(t - 5.0) > 0.05]  # away from them, the cubic's accuracy
    motion = track.evaluate(t)
    assert np.abs(motion.angle[:, 0] - amplitude * np.sin(omega * t)).max() < 1e-7
    assert np.abs(motion.rate[:, 0] - amplitude * omega * np.cos(omega * t)).max() < 1e-5
    assert np.abs(motion.acc[:, 1] + amplitude * omega**2 * np.cos(omega * t)).max() < 1e-4
    beyond = track.evaluate(np.array([25.0]))
    assert beyond.angle[0] == pytest.approx((amplitude * np.sin(omega * 20), amplitude * np.cos(omega * 20)))
    assert not beyond.rate.any()


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=12))
def test_random_bytes_are_decoded_or_refused_with_a_protocol_error(data):
    for decode in (p.decode_tpdo, p.decode_rpdo, p.sync_counter):
        try:
            decode(data)
        except ProtocolError:
            pass
