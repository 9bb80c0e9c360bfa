"""The MAVLink module: pymavlink's bytes through the decoder (fuzzed), and the driver against its
emulator over UDP on 127.0.0.1: the message the vehicle sends, the truth at its nominal scale,
sequence gaps and garbage counted, a stream that stops."""
import re
import socket

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from triadcal.plugins.api import DeviceContext, DeviceError, DeviceTimeout, ProtocolError, SettingsError
from triadcal.plugins.emulation.links import UdpLink
from triadcal.plugins.emulation.rig import EmulatedRig, EmulatorHost, SimClock
from triadcal.plugins.module_mavlink import plugin
from triadcal.plugins.module_mavlink import protocol as p
from triadcal.plugins.module_mavlink.emulator import ModuleMavlinkEmulator
from triadcal.plugins.module_mavlink.unasked import UnaskedStreams
from triadcal.plugins.testing import collect, read_until_error

TIME_SCALE = 5.0
QUICK_S = 0.25  # the reply timeout where a test waits it out: a vehicle that never answers


def imu(t_us, x=1.0):
    return mavlink.MAVLink_highres_imu_message(t_us, x, 2.0, 3.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)


def test_messages_decode_with_their_units_and_sequence_gaps_are_counted():
    encoder, decoder = p.Encoder(1, 1), p.Decoder()
    frames = [encoder.encode(imu(1000 * k, x=k)) for k in range(5)]
    got = decoder.feed(b"".join(frames[:2] + frames[4:]))  # 2 and 3 lost on the way
    assert [p.imu_sample(m) for m in got] == [p.ImuSample(0.0, (0.0, 2.0, 3.0)), p.ImuSample(0.001, (1.0, 2.0, 3.0)),
                                              p.ImuSample(0.004, (4.0, 2.0, 3.0))]
    assert (decoder.lost, decoder.bad) == (2, 0)
    scaled = mavlink.MAVLink_scaled_imu_message(2500, 10, -20, 1000, 0, 0, 0, 0, 0, 0)
    assert p.imu_sample(p.Decoder().feed(encoder.encode(scaled))[0]) == p.ImuSample(2.5, (10.0, -20.0, 1000.0))
    assert p.IMU_MESSAGES["HIGHRES_IMU"].nominal_per_g == pytest.approx(9.80665)


def test_garbage_is_counted_and_the_messages_around_it_still_decode():
    encoder, decoder = p.Encoder(1, 1), p.Decoder()
    first, second = encoder.encode(imu(1)), encoder.encode(imu(2))
    broken = bytearray(encoder.encode(imu(3)))
    broken[-3] ^= 0xFF  # its CRC no longer matches
    got = decoder.feed(first + b"\x00garbage\xff" + bytes(broken) + second[:7])
    got += decoder.feed(second[7:])
    assert [m.time_usec for m in got] == [1, 2] and decoder.bad >= 2


@given(st.binary(max_size=300), st.binary(max_size=300))
def test_any_bytes_decode_to_messages_or_count_as_bad_never_raise(noise, more):
    decoder = p.Decoder()
    tail = p.Encoder(7, 1).encode(imu(42))
    got = decoder.feed(noise) + decoder.feed(more) + decoder.feed(tail * 20)  # past any frame noise began
    assert all(m.get_type() != "BAD_DATA" for m in got) and decoder.bad >= 0 and decoder.lost >= 0
    assert sum(m.get_srcSystem() == 7 and m.get_msgId() == 105 for m in got) >= 1  # the stream resynchronises


class Vehicle:
    """The emulated vehicle on a UdpLink, polled at TIME_SCALE; its driver from the plugin's factory."""

    def __init__(self, config, **emulator_options):
        self.clock = SimClock(TIME_SCALE)
        rig = EmulatedRig(config, np.random.default_rng(2), clock=self.clock)
        self.emulator = ModuleMavlinkEmulator(rig, UdpLink(**emulator_options.pop("link", {})), **emulator_options)
        self.host = EmulatorHost(rig, [self.emulator]).start()
        self.rig = rig

    def module(self, **settings):
        return plugin.create(plugin.SETTINGS.resolve({"url": self.emulator.link.url, "timeout_s": 1.0, **settings}),
                             DeviceContext(clock=self.clock))


@pytest.fixture
def vehicle(rig_config):
    made = []

    def make(**options):
        made.append(Vehicle(rig_config(), **options))
        return made[-1]

    yield make
    for v in made:
        v.host.close()


def samples(module, n):
    return collect(module.read_outputs, lambda t, w: len(t) >= n, 5.0, 0.01)


def test_outputs_are_the_rigs_at_the_messages_nominal_scale_stamped_with_time_usec(vehicle):
    v = vehicle()
    module = v.module(rate_hz=100.0)
    module.open()
    try:
        assert (module.message.name, module.unit, module.nominal_per_g) == ("HIGHRES_IMU", "counts",
                                                                            pytest.approx(9.80665))
        module.start()
        blocks = []
        t, outputs, lost = collect(lambda: blocks.append(module.read_outputs()) or blocks[-1],
                                   lambda t, w: len(t) >= 50, 5.0, 0.01)
    finally:
        module.close()
    t_usec = np.concatenate([b.t_device_s for b in blocks])  # the messages' own stamps
    assert np.diff(t_usec) == pytest.approx(0.01, abs=1e-6) and lost == 0
    at_rest = v.emulator.to_units("HIGHRES_IMU", v.rig.virtual.outputs(np.zeros(1)))[0]  # noiseless rig, platter still
    assert outputs == pytest.approx(np.tile(at_rest, (len(t), 1)), abs=1e-5)  # float32 of m/s^2
    assert np.linalg.norm(at_rest) == pytest.approx(9.80665, rel=0.05)  # 1 g, at the truth's scale errors


def test_the_vehicle_that_sends_only_raw_imu_is_recorded_in_its_raw_units(vehicle):
    v = vehicle(messages=("RAW_IMU",), raw_per_g=2048.0)
    module = v.module(raw_per_g=2048.0)
    module.open()
    try:
        assert (module.message.name, module.nominal_per_g) == ("RAW_IMU", 2048.0)
        module.start()
        _, outputs, _ = samples(module, 20)
    finally:
        module.close()
    assert np.linalg.norm(np.median(outputs, axis=0)) == pytest.approx(2048.0, rel=0.05)  # 1 g at rest


def test_a_vehicle_without_the_wanted_message_is_one_line(vehicle):
    v = vehicle(messages=("SCALED_IMU",))
    module = v.module(message="HIGHRES_IMU", timeout_s=QUICK_S)
    with pytest.raises(DeviceError) as refused:
        module.open()
    assert str(refused.value) == ("mavlink: the vehicle sends no IMU message: asked by SET_MESSAGE_INTERVAL, it "
                                  "answered HIGHRES_IMU MAV_RESULT_UNSUPPORTED; unasked, it sent no HIGHRES_IMU "
                                  "within 0.25 s")
    with pytest.raises(SettingsError, match="setting 'message' = 'IMU': not allowed; it takes one of auto, "
                                            "HIGHRES_IMU, SCALED_IMU, RAW_IMU"):
        v.module(message="IMU")


def test_dropped_messages_are_counted_from_the_sequence_numbers(vehicle):
    v = vehicle()
    module = v.module()
    module.open()
    try:
        module.start()
        samples(module, 5)
        v.emulator.skip_next(7)
        _, _, lost = samples(module, 40)
    finally:
        module.close()
    assert lost == 7 and module.lost_messages == 7


def error_after(v, fault, **settings):
    """(the module, the error its stream ends with after fault() strikes while it streams)."""
    module = v.module(**settings)
    module.open()
    try:
        module.start()
        samples(module, 5)
        fault()
        return module, read_until_error(module.read_outputs, 5.0, 0.01)
    finally:
        module.close()


def test_garbage_beyond_the_tolerance_ends_the_stream_and_is_counted(vehicle):
    v = vehicle()
    module, error = error_after(v, lambda: v.emulator.send_garbage(200), max_bad_messages=0)
    assert isinstance(error, ProtocolError) and module.bad_messages >= 1
    assert re.fullmatch(r"mavlink: \d+ bad MAVLink messages \(garbage or CRC errors\), 0 tolerated", str(error))


def test_a_stream_that_stops_while_heartbeats_go_on_is_a_timeout(vehicle):
    v = vehicle()
    _, error = error_after(v, lambda: setattr(v.emulator, "mute", True))
    assert isinstance(error, DeviceTimeout)
    assert str(error) == "mavlink: nothing received for 1 s (the device stopped answering)"


def free_udp_port() -> int:
    """A port of 127.0.0.1 free a moment ago, for the host's udpin: to listen on."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_a_vehicle_that_sends_to_the_hosts_udpin_port(vehicle):
    port = free_udp_port()
    v = vehicle(link={"target": ("127.0.0.1", port)})
    module = v.module()
    assert module.url == f"udpin:127.0.0.1:{port}"
    module.open()
    try:
        module.start()
        t, _, _ = samples(module, 10)
    finally:
        module.close()
    assert np.diff(t) == pytest.approx(0.005, abs=1e-6)


def record_vehicle(rig_config, tmp_path, monkeypatch, *module_sets, **emulator_options):
    """`triadcal record` (the command line of docs/protocols/module-mavlink.md) on the simulated stand
    with a vehicle at real pace that sends to its udpin port, the dynamic law cut to 1 s: (the
    emulator, its rig, the run exported). (The record command's own parser alone: the whole CLI's
    imports would take longer than the run.)"""
    import argparse

    from triadcal.app.commands import record
    from triadcal.estimator.runfile import read_run
    from triadcal.estimator.trajectory import HarmonicLaw

    short_law = HarmonicLaw(still_s=0.5, oscillation_s=0.5)
    monkeypatch.setattr(record, "build_trajectory", lambda name, dwell_s, move_s: short_law)
    port = free_udp_port()
    rig = EmulatedRig(rig_config(), np.random.default_rng(4), clock=SimClock(1.0))
    emulator = ModuleMavlinkEmulator(rig, UdpLink(target=("127.0.0.1", port)), **emulator_options)
    with EmulatorHost(rig, [emulator]):
        parser = argparse.ArgumentParser()
        record.register(parser)  # a command registers its options on its own parser (app/cli.py)
        sets = [arg for text in (f"url=udpin:127.0.0.1:{port}", *module_sets) for arg in ("--module-set", text)]
        args = parser.parse_args(["--module", "mavlink", *sets, "--out", str(tmp_path / "rec"),
                                  "--export", str(tmp_path / "run.csv")])
        assert record.run(args) == 0
    return emulator, rig, read_run(tmp_path / "run.csv")


def test_triadcal_record_records_a_vehicle_that_sends_to_its_udpin_port(rig_config, tmp_path, monkeypatch):
    """The run is in m/s^2 with HIGHRES_IMU's nominal scale."""
    emulator, rig, run = record_vehicle(rig_config, tmp_path, monkeypatch)
    assert run.meta.output_unit == "counts" and run.meta.K_nominal_mV_per_g == pytest.approx((9.80665,) * 3)
    assert run.meta.extra["recording"]["devices"]["module"]["model"] == "MAV_AUTOPILOT_GENERIC MAV_TYPE_QUADROTOR"
    at_rest = emulator.to_units("HIGHRES_IMU", rig.virtual.outputs(np.zeros(1)))[0]  # the vehicle's rig lies still
    assert np.median(run.outputs, axis=0) == pytest.approx(at_rest, abs=1e-4)


# --- a vehicle that sets no rate: a telemetry router, a log replay, an older autopilot ---------------

def test_what_streams_unasked_is_told_by_preference_and_its_rate_by_the_median_interval():
    streams = UnaskedStreams()
    for t in (0.0, 0.02, 0.04, 0.08, 0.10):  # one lost at 0.06
        streams.add(p.IMU_MESSAGES["HIGHRES_IMU"].id, t)
    for k in range(40):
        streams.add(p.IMU_MESSAGES["RAW_IMU"].id, k * 0.001)
    ids = [m.id for m in p.IMU_MESSAGES.values()]
    assert streams.first_streaming(ids, 0.0) == p.IMU_MESSAGES["HIGHRES_IMU"].id  # preferred, though fewer
    assert streams.first_streaming(ids[1:2], 0.0) is None  # SCALED_IMU never came
    assert streams.rate_hz(p.IMU_MESSAGES["HIGHRES_IMU"].id) == pytest.approx(50.0)
    streams.add(7, 1.5)
    streams.add(7, 1.5)
    assert streams.rate_hz(7) is None  # stamps that do not advance give no rate


def ignored_rate_warning(why: str) -> str:
    return (f"mavlink: the vehicle did not set the rate of HIGHRES_IMU (asked by SET_MESSAGE_INTERVAL, it {why}): "
            f"recording HIGHRES_IMU as it comes, 50 Hz measured against the 200 Hz asked")


IGNORED = "gave no reply within 0.25 s"
DENIED = ("answered HIGHRES_IMU MAV_RESULT_DENIED, SCALED_IMU MAV_RESULT_DENIED, RAW_IMU MAV_RESULT_DENIED")


@pytest.mark.parametrize("commands, why", [("ignore", IGNORED), ("deny", DENIED)])
def test_a_vehicle_that_sets_no_rate_is_recorded_as_it_streams_with_one_warning(vehicle, commands, why):
    v = vehicle(commands=commands, stream_hz=50.0)
    module = v.module(rate_hz=200.0, timeout_s=QUICK_S)
    module.open()
    try:
        assert module.message.name == "HIGHRES_IMU" and module.sample_rate_hz == pytest.approx(50.0, rel=1e-9)
        assert module.warnings == (ignored_rate_warning(why),)
        module.start()  # no command: it would go unanswered or refused again
        blocks = []
        _, outputs, lost = collect(lambda: blocks.append(module.read_outputs()) or blocks[-1],
                                   lambda t, w: len(t) >= 20, 5.0, 0.01)
        module.stop()
    finally:
        module.close()
    assert np.diff(np.concatenate([b.t_device_s for b in blocks])) == pytest.approx(0.02, abs=1e-6) and lost == 0
    at_rest = v.emulator.to_units("HIGHRES_IMU", v.rig.virtual.outputs(np.zeros(1)))[0]
    assert outputs == pytest.approx(np.tile(at_rest, (len(outputs), 1)), abs=1e-5)


def test_a_vehicle_that_answers_sets_the_rate_asked_and_warns_of_nothing(vehicle):
    module = vehicle().module(rate_hz=100.0)
    module.open()
    try:
        assert module.sample_rate_hz == 100.0 and module.warnings == ()
    finally:
        module.close()


@pytest.mark.parametrize("commands, why", [("ignore", IGNORED), ("deny", DENIED)])
def test_a_vehicle_that_neither_sets_the_rate_nor_streams_is_refused_in_one_line(vehicle, commands, why):
    module = vehicle(commands=commands, mute=True).module(timeout_s=QUICK_S)
    with pytest.raises(DeviceError) as refused:
        module.open()
    assert str(refused.value) == (f"mavlink: the vehicle sends no IMU message: asked by SET_MESSAGE_INTERVAL, it "
                                  f"{why}; unasked, it sent no HIGHRES_IMU, SCALED_IMU or RAW_IMU within 0.25 s")


def test_a_link_where_nothing_answers_is_refused_in_one_line():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as deaf:
        deaf.bind(("127.0.0.1", 0))
        url = f"udpout:127.0.0.1:{deaf.getsockname()[1]}"
        module = plugin.create(plugin.SETTINGS.resolve({"url": url, "timeout_s": QUICK_S}), DeviceContext())
        with pytest.raises(DeviceTimeout) as refused:
            module.open()
    assert str(refused.value) == f"mavlink: no HEARTBEAT from a vehicle on {url} within 1.5 s"  # one a second


def test_the_engines_connect_step_says_the_rate_was_not_set(vehicle, tmp_path):
    """The warning the window's log and `triadcal run` show: the engine's connect step's messages."""
    import triadcal.plugins.sim.plugin as sim_plugin
    from triadcal.app.session.engine import Engine, EngineSpec
    from triadcal.app.session.job_listener import ControlledListener
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.plugins.manager import load_plugins

    class Listener(ControlledListener):
        def __init__(self):
            super().__init__()
            self.messages = []

        def on_message(self, text):
            self.messages.append(text)

    v = vehicle(commands="ignore", stream_hz=50.0)
    plugins = load_plugins(discover=False, extra={"sim": sim_plugin, "module_mavlink": plugin})
    engine, listener = Engine(EngineSpec.of(plugins, tmp_path / "recordings")), Listener()
    choices = {"stand": DeviceChoice("sim", {"preset": "table4-exp1", "seed": 3}),
               "module": DeviceChoice("mavlink", {"url": v.emulator.link.url, "timeout_s": QUICK_S})}
    try:
        summary = engine.connect(listener, choices, False)
    finally:
        engine.close()
    assert summary.sample_rate_hz == pytest.approx(50.0)
    assert listener.messages[1:] == [f"warning: {ignored_rate_warning(IGNORED)}"]


def test_triadcal_record_warns_on_stderr_and_records_what_arrives(rig_config, tmp_path, monkeypatch, capsys):
    _, _, run = record_vehicle(rig_config, tmp_path, monkeypatch, f"timeout_s={QUICK_S}", commands="ignore",
                               stream_hz=50.0)
    assert f"warning: {ignored_rate_warning(IGNORED)}\n" in capsys.readouterr().err
    assert np.median(np.diff(run.t)) == pytest.approx(0.02, rel=0.01)
