"""The serial module driver: scripted bytes on loop://, and its emulator over TCP and a pty (a dropped
link is the conformance kit's, in test_wire_contract.py)."""
import numpy as np
import pytest
import serial

from triadcal.estimator.model import sensor_output, specific_force
from triadcal.plugins.api import DeviceTimeout, ManualClock, MonotonicClock, ProtocolError
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.module_serial import protocol as p
from triadcal.plugins.module_serial.driver import SerialModule
from triadcal.plugins.wire import DeviceTimeSync

TIME_SCALE = 20.0


def scripted(data: bytes):
    """An open_port that hands the driver a loop:// port already holding `data`, as if sent by a module."""
    port = serial.serial_for_url("loop://", timeout=0.02)
    port.write(data)
    return lambda url, baudrate, device: port


def test_loop_frames_become_mV_with_gaps_counted_and_a_bad_crc_skipped():
    frames = [p.encode_sample(k, 0.01 * k, (1_000 * k, -2_500_000, 7)) for k in (0, 1, 2, 3, 5, 6)]
    frames[2] = frames[2][:-2] + b"\x00\x00"  # sample 2 arrives with a bad CRC
    module = SerialModule("loop://", max_corrupt_frames=1, time_sync=DeviceTimeSync(ManualClock(100.0)),
                          open_port=scripted(p.encode_info(100.0, 500, "SCRIPT") + p.encode_ack(p.START)
                                             + b"".join(frames) + p.encode_ack(p.STOP)))
    module.open()
    assert (module.info.model, module.sample_rate_hz) == ("SCRIPT", 100.0)
    module.start()
    block = module.read_outputs()
    got_t, got_w, lost = [block.t_s], [block.outputs], block.lost
    while sum(len(t) for t in got_t) < 5:
        block = module.read_outputs()
        got_t.append(block.t_s), got_w.append(block.outputs)
        lost += block.lost
    t, w = np.concatenate(got_t), np.vstack(got_w)
    np.testing.assert_allclose(t, 100.0 + 0.01 * np.array([0, 1, 3, 5, 6]))  # device times on the host base
    np.testing.assert_allclose(w[:, 0], 500e-6 * 1_000 * np.array([0, 1, 3, 5, 6]))  # counts x 500 nV in mV
    assert w[0, 1] == pytest.approx(-1250.0) and block.unit == "mV"
    assert lost == 2 and module.corrupt_frames == 1
    module.stop()  # acknowledged by the script's last frame
    module.close()


def test_a_module_that_never_answers_times_out_at_open():
    module = SerialModule("loop://", timeout_s=0.2, open_port=scripted(b""))
    with pytest.raises(DeviceTimeout, match="module-serial INFO: no reply within 0.2 s"):
        module.open()


@pytest.fixture(params=["tcp", "pty"])
def served(request, rig_config):
    with serve(["module-serial"], rig_config(), np.random.default_rng(1), link=request.param,
               clock=SimClock(TIME_SCALE)) as s:
        yield s


@pytest.fixture
def module(served):
    # a loaded machine may pause the link; the map keeps its first offset: the stamps' spacing is the module's
    driver = SerialModule(served.addresses["module-serial"], timeout_s=2.0,
                          time_sync=DeviceTimeSync(MonotonicClock(), window_s=np.inf))
    driver.open()
    yield driver
    driver.close()


def test_outputs_at_rest_match_the_sensor_model(module, served, collect):
    module.start()
    t, w, lost = collect(module.read_outputs, lambda t, w: len(t) >= 100)
    assert module.sample_rate_hz == 200.0 and lost == 0
    np.testing.assert_allclose(np.diff(t), 1 / 200.0, atol=2e-6)
    config = served.rig.config
    s = config.truth.stand
    f = specific_force(np.array([s.dlambda1]), np.array([s.dlambda2]), *np.zeros((4, 1)), config.lever_arm_m,
                       s.dpsi, s.dtheta, config.g)
    expected = sensor_output(f, config.truth.triad, np.zeros_like(f))[0]  # noise-free rig, at rest
    np.testing.assert_allclose(w, np.broadcast_to(expected, w.shape), atol=1e-3)  # 1 uV counts
    assert expected[0] > 1600  # the x axis points up at rest: W0 + K


def test_set_rate_is_applied(served):
    module = SerialModule(served.addresses["module-serial"], sample_rate_hz=100.0, timeout_s=0.5)
    module.open()
    try:
        assert module.sample_rate_hz == 100.0
    finally:
        module.close()


def test_a_module_that_stops_answering_times_out(module, served, wait_until):
    module.start()
    served.emulators["module-serial"].mute = True
    with pytest.raises(DeviceTimeout, match="module-serial: nothing received for 2 s"):
        wait_until(lambda: module.read_outputs() and False, what="the timeout")


def test_a_bad_crc_ends_the_stream_with_a_protocol_error(module, served, wait_until):
    module.start()
    served.emulators["module-serial"].corrupt_next(1)
    with pytest.raises(ProtocolError, match="module-serial: frame with a bad CRC from the module"):
        wait_until(lambda: module.read_outputs() and False, what="the bad CRC")
