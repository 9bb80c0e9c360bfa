"""The CAN stand driver against its emulator on python-can's virtual bus."""
import numpy as np
import pytest

from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.api import (
    DeviceError,
    DeviceTimeout,
    LimitError,
    ManualClock,
    ProtocolError,
    StandLimits,
    StandState,
)
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.stand_can.driver import CanStand
from triadcal.plugins.wire import DeviceTimeSync

TIME_SCALE = 20.0
LIMITS = StandLimits(90 * DEG, 120 * DEG, (-10 * DEG, 190 * DEG), None)


@pytest.fixture
def served(rig_config, can_bus):
    with serve(["stand-can"], rig_config(), np.random.default_rng(1), clock=SimClock(TIME_SCALE), limits=LIMITS,
               can_bus=can_bus, can_node=0x21) as s:
        yield s


@pytest.fixture
def stand(served, can_bus):
    driver = CanStand(can_bus, node=0x21, timeout_s=0.5, time_sync=DeviceTimeSync(ManualClock(), window_s=np.inf))
    driver.open()
    yield driver
    driver.close()


def emulator(served):
    return served.emulators["stand-can"]


def test_open_reads_identity_and_limits(stand):
    assert (stand.info.model, stand.info.serial_number, stand.info.firmware) == ("model 2", "1", "1.0")
    assert stand.limits.lambda1_range_rad == pytest.approx(LIMITS.lambda1_range_rad)
    assert stand.limits.lambda2_range_rad is None
    assert stand.limits.peak_acc_rad_s2 == pytest.approx(LIMITS.peak_acc_rad_s2)


def test_a_static_plan_runs_through_its_positions(stand, collect):
    plan = StaticPlan(((0.0, 0.0), (90 * DEG, 0.0), (90 * DEG, -300 * DEG)), dwell_s=1.0, move_s=8.0)
    stand.run_trajectory(plan)
    assert stand.status().state == StandState.RUNNING
    dwell_readings = 0.9 * plan.dwell_s * stand.telemetry_hz

    def readings_at(angles, position):
        return (np.abs(angles - position).max(axis=1) < 1e-6).sum()

    # The heartbeat's IDLE may arrive before the last dwell's readings are taken: wait for
    # those readings too, on the data, so that a loaded machine cannot cut them short.
    t, angles, lost = collect(stand.read_angles, lambda t, a: stand.status().state == StandState.IDLE
                              and readings_at(a, plan.positions_rad[-1]) >= dwell_readings, timeout_s=5)
    assert lost == 0
    np.testing.assert_allclose(np.diff(t), 1 / stand.telemetry_hz, atol=1e-9)  # t0 + seq / rate
    for position in plan.positions_rad[:-1]:  # it dwelt at every position on the way
        assert readings_at(angles, position) >= dwell_readings
    rate = np.abs(np.diff(angles, axis=0)) / np.diff(t)[:, None]
    assert rate.max() <= LIMITS.peak_rate_rad_s


def test_limits_are_checked_locally_and_by_the_stand(stand, served):
    with pytest.raises(LimitError, match="lambda1 spans"):
        stand.run_trajectory(HarmonicLaw())
    assert "RUN_HARMONIC" not in emulator(served).commands
    with pytest.raises(LimitError, match="lambda1 = 200.000 deg is outside"):
        stand.move_to(200 * DEG, 0.0)
    served.rig.stand.limits = StandLimits(10 * DEG, 120 * DEG, (-10 * DEG, 190 * DEG), None)
    with pytest.raises(LimitError, match="RUN_PLAN refused: 0x11 peak rate above the limit"):
        stand.run_trajectory(StaticPlan(((0.0, 0.0), (60 * DEG, 0.0)), dwell_s=1.0, move_s=2.0))  # 56 deg/s


def test_a_silent_stand_times_out_and_still_gets_the_stop(stand, served, wait_until):
    emulator(served).mute = True
    with pytest.raises(DeviceTimeout, match="stand-can: nothing received for 0.5 s"):
        wait_until(lambda: stand.read_angles() and False, what="the timeout")
    with pytest.raises(DeviceTimeout, match="STOP .node 0x21.: no reply"):
        stand.stop()
    assert emulator(served).commands[-1] == "STOP"


def test_an_emergency_frame_ends_the_stream_with_the_fault(stand, served, wait_until):
    emulator(served).inject_fault(0x04)
    with pytest.raises(DeviceError, match=r"stand-can: the stand reports fault 0x04 \(emergency stop pressed\)"):
        wait_until(lambda: stand.read_angles() and False, what="the fault")
    assert stand.status().state == StandState.FAULT
    stand.stop()
    stand.clear_fault()
    wait_until(lambda: stand.status().state == StandState.IDLE, what="the cleared fault")


def test_a_malformed_frame_is_a_protocol_error(stand, served, wait_until):
    emulator(served).corrupt_next(1)
    with pytest.raises(ProtocolError, match="stand-can: malformed frame from the stand .*7 data bytes"):
        wait_until(lambda: stand.read_angles() and False, what="the malformed frame")
