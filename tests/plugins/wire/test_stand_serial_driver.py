"""The serial stand driver against its emulator over real byte streams (TCP and a pty)."""
import numpy as np
import pytest

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import (
    DeviceDisconnected,
    DeviceError,
    DeviceTimeout,
    LimitError,
    ManualClock,
    MonotonicClock,
    ProtocolError,
    StandLimits,
    StandState,
)
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.stand_serial.driver import SerialStand
from triadcal.plugins.wire import DeviceTimeSync

TIME_SCALE = 20.0  # simulated seconds per second

LIMITS = StandLimits(90 * DEG, 120 * DEG, None, (-180 * DEG, 180 * DEG))


@pytest.fixture(params=["tcp", "pty"])
def served(request, rig_config):
    with serve(["stand-serial"], rig_config(), np.random.default_rng(1), link=request.param,
               clock=SimClock(TIME_SCALE), limits=LIMITS) as s:
        yield s


@pytest.fixture
def stand(served):
    driver = SerialStand(served.addresses["stand-serial"], timeout_s=0.5,
                         time_sync=DeviceTimeSync(ManualClock(), window_s=np.inf))
    driver.open()
    yield driver
    driver.close()


def emulator(served):
    return served.emulators["stand-serial"]


def test_open_reads_identity_and_limits_from_the_stand(stand):
    assert (stand.info.model, stand.info.serial_number, stand.info.firmware) == ("EMU-2AX", "0001", "1.0")
    assert stand.limits.peak_rate_rad_s == pytest.approx(LIMITS.peak_rate_rad_s)
    assert stand.limits.lambda1_range_rad is None
    assert stand.limits.lambda2_range_rad == pytest.approx(LIMITS.lambda2_range_rad)


def test_a_move_streams_readings_that_obey_the_limits_and_reach_the_target(stand, wait_until, collect):
    target = (30 * DEG, -45 * DEG)
    stand.move_to(*target)
    t, angles, lost = collect(stand.read_angles, lambda t, a: len(a) and np.allclose(a[-1], target, atol=1e-8))
    assert lost == 0
    np.testing.assert_allclose(np.diff(t), 1 / stand.telemetry_hz, atol=2e-6)  # device time stamps, us resolution
    rate = np.abs(np.diff(angles, axis=0)) / np.diff(t)[:, None]
    assert rate.max() <= LIMITS.peak_rate_rad_s * 1.001
    assert rate.max() > 0.5 * LIMITS.peak_rate_rad_s  # the planner used the stand's speed
    wait_until(lambda: stand.status().state == StandState.IDLE, what="the end of the move")
    assert stand.status().angles_rad == pytest.approx(target, abs=1e-8)


def test_a_trajectory_outside_the_limits_is_refused_before_anything_is_sent(stand, served):
    with pytest.raises(LimitError, match="lambda2 spans -200.0..200.0 deg"):
        stand.run_trajectory(HarmonicLaw(A2_rad=200 * DEG))
    assert "HARM" not in emulator(served).commands


def test_the_stands_own_refusal_is_a_limit_error_with_its_code(stand, served):
    served.rig.stand.limits = StandLimits(10 * DEG, 120 * DEG)  # the stand's limits changed since open()
    with pytest.raises(LimitError, match="HARM refused: E11 peak rate 75.4 deg/s exceeds"):
        stand.run_trajectory(HarmonicLaw())
    assert served.rig.stand.state(served.rig.clock.now()) == StandState.IDLE


def test_a_disconnect_ends_the_stream_with_a_clear_message(stand, served, wait_until):
    emulator(served).disconnect()
    with pytest.raises(DeviceDisconnected, match="stand-serial: the link to .* is gone"):
        wait_until(lambda: stand.read_angles() and False, what="the disconnect")
    with pytest.raises(DeviceDisconnected):
        stand.stop()


def test_a_stand_that_stops_answering_times_out_and_still_gets_the_stop(stand, served, wait_until):
    emulator(served).mute = True
    with pytest.raises(DeviceTimeout, match="stand-serial: nothing received for 0.5 s"):
        wait_until(lambda: stand.read_angles() and False, what="the timeout")
    with pytest.raises(DeviceTimeout, match="stand-serial STOP: no reply within 0.5 s"):
        stand.stop()
    assert emulator(served).commands[-1] == "STOP"  # sent, though never confirmed


def test_a_corrupt_line_is_a_protocol_error(stand, served, wait_until):
    emulator(served).corrupt_next(1)
    with pytest.raises(ProtocolError, match="stand-serial: corrupt line from the stand .*checksum"):
        wait_until(lambda: stand.read_angles() and False, what="the corrupt line")
    stand.stop()  # the link still works: the stop is confirmed
    assert emulator(served).commands[-1] == "STOP"


def test_corrupt_lines_within_the_tolerance_are_lost_readings(served, collect):
    # The map keeps its first offset, so the stamps' spacing is the stand's: a refit under a
    # loaded machine's late arrivals would move host times and hide or fake a gap.
    stand = SerialStand(served.addresses["stand-serial"], timeout_s=0.5, max_corrupt_lines=3,
                        time_sync=DeviceTimeSync(MonotonicClock(), window_s=np.inf))
    stand.open()
    try:
        # A gap shows only after a reading: lines corrupted before the stream's first good one
        # would be lost unseen (a loaded machine delivers the first telemetry after open()).
        before, _, _ = collect(stand.read_angles, lambda t, a: len(t) > 0)
        emulator(served).corrupt_next(2)
        # A lost reading is counted when the next good one arrives, after corrupt_lines
        # went up: wait for the gap to show in the readings taken, not for the counter.
        t, _, lost = collect(stand.read_angles, lambda t, a: stand.corrupt_lines >= 2
                             and missing_readings(np.r_[before[-1], t], stand) >= 2)
        assert lost == missing_readings(np.r_[before[-1], t], stand)  # sequence numbers and stamps agree
        assert lost >= 2  # more only if a loaded machine made the emulator skip a backlog
    finally:
        stand.close()


def missing_readings(t, stand) -> int:
    """Readings missing from the device time stamps t of a stream at stand.telemetry_hz."""
    return int(np.sum(np.round(np.diff(t) * stand.telemetry_hz) - 1))


def test_a_drive_fault_is_reported_and_can_be_cleared(stand, served, wait_until, collect):
    emulator(served).inject_fault("F02")
    with pytest.raises(DeviceError, match="stand-serial: the stand reports fault F02: following error"):
        wait_until(lambda: stand.read_angles() and False, what="the fault")
    status = stand.status()
    assert status.state == StandState.FAULT and status.fault == "F02 following error"
    with pytest.raises(DeviceError, match="fault F02"):  # commands are refused until the fault is cleared
        stand.move_to(0.1, 0.1)
    stand.clear_fault()
    assert stand.status().state == StandState.IDLE
    collect(stand.read_angles, lambda t, a: len(t) > 3)
