"""The CANopen inclinometer: CiA 410 process data on bytes (and fuzzed), and the driver against its
emulator (a canopen LocalNode on python-can's virtual bus) on the rig's levelling truth, with its faults."""
import threading

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from triadcal.estimator.model import ARCMIN
from triadcal.plugins.api import DeviceContext, DeviceError, DeviceTimeout, ProtocolError, SettingsError
from triadcal.plugins.can_bus import open_bus
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.level_canopen import plugin
from triadcal.plugins.level_canopen import protocol as p

TIME_SCALE = 10.0


def test_slopes_round_trip_and_the_resolution_scales_them():
    assert p.decode_slopes(p.encode_slopes(p.Slopes(-1234, 32767))) == p.Slopes(-1234, 32767)
    assert p.resolution_deg(10) == pytest.approx(0.01)
    assert p.to_steps(0.5, 0.01) == 50 and p.to_steps(-400.0, 0.01) == -2**15  # a saturated sensor
    with pytest.raises(ProtocolError, match="TPDO1 has 3 data bytes, expected 4"):
        p.decode_slopes(b"\x01\x02\x03")
    with pytest.raises(ProtocolError, match="resolution 0x6000 = 7: CiA 410 defines 1, 10, 100, 1000"):
        p.resolution_deg(7)


@given(st.binary(max_size=12))
def test_any_tpdo_payload_decodes_or_is_a_protocol_error(data):
    try:
        slopes = p.decode_slopes(data)
    except ProtocolError:
        assert len(data) != 4
    else:
        assert p.encode_slopes(slopes) == data


@given(st.integers(min_value=-2**20, max_value=2**20))
def test_any_resolution_value_is_accepted_or_a_protocol_error(value):
    try:
        assert p.resolution_deg(value) > 0
    except ProtocolError:
        assert value not in p.RESOLUTIONS_MDEG


@pytest.fixture
def inclinometer(rig_config, can_channel):
    """(the emulator on the rig, a factory of the plugin's device on the same virtual channel)."""
    config = rig_config()
    with serve(["level-canopen"], config, np.random.default_rng(5), clock=SimClock(TIME_SCALE),
               can_bus=lambda: open_bus("virtual", can_channel)) as served:
        def create(**settings):
            return plugin.create(plugin.SETTINGS.resolve({"interface": "virtual", "channel": can_channel,
                                                          "timeout_s": 1.0, **settings}), DeviceContext())
        yield served.emulators["level-canopen"], create, config.truth.stand


def test_the_reading_is_the_rigs_dpsi_minus_dlambda2_within_its_sigma(inclinometer):
    emulator, create, truth = inclinometer
    emulator.noise_arcmin = 1.0
    reading = create(settle_s=2.0, rate_hz=50.0, sigma_arcmin=0.1).read_level()
    quantum = 0.01 * 60 / np.sqrt(12)  # the generic EDS's resolution, 0.01 deg
    assert reading.sigma_arcmin == pytest.approx(np.sqrt(0.1**2 + 1.0**2 / 100 + quantum**2), rel=0.15)
    assert abs(reading.delta_psi_minus_delta_lambda2_arcmin - truth.level_check / ARCMIN) < 4 * reading.sigma_arcmin


def test_the_long_axis_mounting_sign_and_zero(inclinometer):
    emulator, create, truth = inclinometer
    emulator.noise_arcmin = 0.0
    device = create(axis="long", sign=-1, zero_arcmin=2.0, settle_s=0.1)
    reading = device.read_level()
    assert reading.delta_psi_minus_delta_lambda2_arcmin == pytest.approx(-truth.dtheta / ARCMIN - 2.0, abs=0.3)
    assert device.info.model == "product 0x04100001" and device.info.serial_number == "1"


def fault_while_reading(emulator, device, fault):
    """read_level() with fault() struck once the device streams; what it raises."""
    def strike():
        while emulator.node.nmt.state != "OPERATIONAL" and not done.is_set():
            done.wait(0.01)
        fault()

    done = threading.Event()
    thread = threading.Thread(target=strike, daemon=True)
    thread.start()
    try:
        with pytest.raises(DeviceError) as raised:
            device.read_level()
    finally:
        done.set()
        thread.join(timeout=5)
    return raised.value


def test_a_lost_heartbeat_ends_the_reading_in_one_line(inclinometer):
    emulator, create, _ = inclinometer
    error = fault_while_reading(emulator, create(settle_s=1000.0), emulator.disconnect)
    assert isinstance(error, DeviceTimeout)
    assert str(error) == "level-canopen: heartbeat of the inclinometer (node 48) lost for more than 1 s"


def test_an_emcy_ends_the_reading_in_one_line(inclinometer):
    emulator, create, _ = inclinometer
    error = fault_while_reading(emulator, create(settle_s=1000.0), lambda: emulator.inject_emcy(0x4210))
    assert str(error) == "level-canopen: the inclinometer (node 48) sent EMCY 0x4210 temperature (error register 0x01)"


def test_no_inclinometer_on_the_bus_and_bad_settings_are_one_line(inclinometer):
    _, create, _ = inclinometer
    with pytest.raises(DeviceTimeout, match=r"level-canopen: the inclinometer \(node 49\) does not answer by SDO"):
        create(node=49).read_level()
    with pytest.raises(SettingsError, match="setting 'axis' = 'z': not allowed; it takes one of long, lateral"):
        create(axis="z")
