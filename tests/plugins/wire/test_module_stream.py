"""The configurable stream module through its plugin's factory, against the emulated board on real
bytes (TCP and a pty): the conformance kit, outputs against the simulator's truth, garbage
counted and tolerated or ending the stream, and faults of a run (the stream stops, garbage)
that stop the stand and keep the recording."""
import json
import threading

import numpy as np
import pytest

import triadcal.plugins.module_stream.plugin as stream_plugin
import triadcal.plugins.stand_serial.plugin as stand_serial
from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import DeviceContext, ProtocolError, StandState
from triadcal.plugins.emulation.links import TcpLink
from triadcal.plugins.emulation.rig import EmulatedRig, EmulatorHost, SimClock
from triadcal.plugins.module_stream.emulator import StreamBoardEmulator
from triadcal.plugins.module_stream.protocol import StreamFormat
from triadcal.plugins.stand_serial.emulator import StandSerialEmulator
from triadcal.plugins.testing import Connection, ModuleConformance
from triadcal.plugins.testing.harness import collect, read_until_error, wait_until
from triadcal.resources import resource_dir

TIME_SCALE = 5.0  # simulated seconds per second
RATE_HZ = 200.0  # the rig's (make_config's)
TIMEOUT_S = 2.0  # real seconds of silence before the driver gives up: generous on a loaded machine
CSV = {"format": "csv", "fields": "t,wx,wy,wz", "time_unit": "s", "unit": "mV", "sample_rate_hz": RATE_HZ}


def adxl355_settings() -> dict:
    """The shipped ADXL355 profile's stream, at the rig's rate."""
    profile = json.loads((resource_dir("profiles") / "stream-adxl355.json").read_text())
    return {**{k: v for k, v in profile["module"]["settings"].items() if k != "url"}, "sample_rate_hz": RATE_HZ}


class Board:
    """A StreamBoardEmulator on a rig of its own (a SimClock, the context's clock too), and the
    driver from the plugin's factory with `settings`."""

    def __init__(self, config, link, settings: dict, time_scale: float = TIME_SCALE):
        self.settings = stream_plugin.SETTINGS.resolve({**settings, "url": link.url, "timeout_s": TIMEOUT_S})
        self.rig = EmulatedRig(config, np.random.default_rng(0), clock=SimClock(time_scale))
        self.emulator = StreamBoardEmulator(self.rig, link, StreamFormat.from_settings(self.settings),
                                            rate_hz=RATE_HZ, scale=self.settings["scale"],
                                            gyro_scale_dps=self.settings["gyro_scale_dps"])
        self.context = DeviceContext(clock=self.rig.clock)
        self.module = stream_plugin.create(self.settings, self.context)


class StreamBoard(ModuleConformance):
    plugin_name, plugin, device_name = "module_stream", stream_plugin, "stream"
    link = "tcp_link"
    clock_tolerance_s = 2.0  # the first reading's latency on a loaded machine, times TIME_SCALE
    link_lost_match = "stream: the link to .* is gone"

    def board_settings(self) -> dict:
        return CSV

    @pytest.fixture
    def connection(self, request, rig_config):
        board = Board(rig_config(), request.getfixturevalue(self.link), self.board_settings())
        with EmulatorHost(board.rig, [board.emulator]):
            yield Connection(self.create(board.context, **board.settings), board.context,
                             drop_link=board.emulator.disconnect, poll_s=0.01)


class TestCsvLinesOverTcp(StreamBoard):
    pass


class TestAdxl355FramesOverPty(StreamBoard):
    link = "pty_link"

    def board_settings(self) -> dict:
        return adxl355_settings()


@pytest.mark.parametrize("link,settings", [("tcp_link", CSV), ("pty_link", adxl355_settings())],
                         ids=["csv", "adxl355"])
def test_outputs_are_the_simulators_and_garbage_is_counted(request, rig_config, link, settings):
    board = Board(rig_config(noise_mg=0.0), request.getfixturevalue(link), {**settings, "max_garbage": 3})
    with EmulatorHost(board.rig, [board.emulator]):
        module = board.module
        module.open()
        blocks = []

        def read():
            blocks.append(module.read_outputs())
            return blocks[-1]

        try:
            module.start()
            collect(read, lambda t, w: len(t) >= 20, 5.0, 0.01)
            board.emulator.garbage_next(2)
            collect(read, lambda t, w: len(t) >= 200, 5.0, 0.01)
        finally:
            module.close()
    t, outputs = np.concatenate([b.t_device_s for b in blocks]), np.vstack([b.outputs for b in blocks])
    binary = settings["format"] == "binary"
    assert module.garbage_frames == 2 or (binary and module.garbage_frames > 2)  # noise may look like a sync
    assert sum(b.lost for b in blocks) == (2 if binary else 0) and module.unit == settings["unit"]
    # The stand rests at its start, so the noise-free triad's outputs are the simulator's at any time;
    # the wire carries integer counts (binary) or repr() floats (csv).
    expected = board.rig.virtual.outputs(np.array([0.0]))[0]
    assert np.max(np.abs(outputs - expected)) <= (0.5 if settings["format"] == "binary" else 1e-9)
    steps = np.round(np.diff(t) * RATE_HZ)  # the board's stamps, one period apart but where
    # the two garbled samples are missing
    assert np.allclose(np.diff(t), steps / RATE_HZ, atol=1e-9) and steps.sum() == len(t) - 1 + 2


def test_garbage_beyond_the_tolerance_ends_the_stream_saying_how_much(rig_config, tcp_link):
    board = Board(rig_config(), tcp_link, {**CSV, "max_garbage": 2})
    with EmulatorHost(board.rig, [board.emulator]):
        board.module.open()
        try:
            board.module.start()
            collect(board.module.read_outputs, lambda t, w: len(t) >= 5, 5.0, 0.01)
            board.emulator.garbage_next(3)
            error = read_until_error(board.module.read_outputs, 5.0, 0.01)
        finally:
            board.module.close()
    assert isinstance(error, ProtocolError)
    assert str(error).startswith("stream: 3 garbage frames or lines (2 tolerated); the last: line ")


def test_start_and_stop_commands_reach_the_board(rig_config, tcp_link):
    board = Board(rig_config(), tcp_link, {**CSV, "start_command": "S\\n", "stop_command": "X\\r\\n"})
    with EmulatorHost(board.rig, [board.emulator]):
        board.module.open()
        try:
            board.module.start()
            board.module.stop()
            wait_until(lambda: board.emulator.received == b"S\nX\r\n", 5.0, "the commands at the board")
        finally:
            board.module.close()


# --- faults of a run: the serial stand and the stream board on one rig ---

FAULT_TIME_SCALE = 10.0  # the 30 s trajectory lasts 3 s of real time
TRAJECTORY = HarmonicLaw(A1_rad=90 * DEG, T1_s=10.0, A2_rad=30 * DEG, T2_s=6.0, still_s=1.0, oscillation_s=29.0,
                         ramp_s=4.0)
FAULT_AT_S = 2.0
FAULT_TIMEOUT_S = 1.0  # real seconds: a silent stream is found 10 s of run time after it fell silent


@pytest.fixture
def run_with_fault(rig_config, tmp_path):
    """Runs TRAJECTORY on the serial stand and the stream board; `fault(board)` strikes at FAULT_AT_S."""
    rig = EmulatedRig(rig_config(noise_mg=15.0), np.random.default_rng(3), clock=SimClock(FAULT_TIME_SCALE))
    stand_link, board_link = TcpLink(), TcpLink()
    stand_emulator = StandSerialEmulator(rig, stand_link)
    settings = stream_plugin.SETTINGS.resolve({**CSV, "url": board_link.url, "timeout_s": FAULT_TIMEOUT_S,
                                               "max_garbage": 2})
    board = StreamBoardEmulator(rig, board_link, StreamFormat.from_settings(settings), rate_hz=RATE_HZ)
    context = DeviceContext(clock=rig.clock)
    host = EmulatorHost(rig, [stand_emulator, board]).start()
    stand = stand_serial.create(stand_serial.SETTINGS.resolve({"url": stand_link.url, "timeout_s": FAULT_TIMEOUT_S}),
                                context)
    module = stream_plugin.create(settings, context)

    def run(fault):
        stand.open()
        module.open()
        runner = ProcedureRunner(stand, module, TRAJECTORY, clock=rig.clock, abort=threading.Event(),
                                 recorder=Recorder(tmp_path / "run", meta=rig.virtual.meta(None)),
                                 poll_interval_s=0.01, data_timeout_s=20.0)
        struck = []

        def on_chunk(chunk):
            if not struck and len(chunk) and chunk.t_s[-1] > FAULT_AT_S:
                struck.append(chunk.t_s[-1])
                fault(board)

        runner.subscribe(on_chunk)
        outcome = runner.run()
        commands = stand_emulator.commands
        assert "STOP" in commands[commands.index("HARM"):]  # the stand was told to stop after the start
        assert rig.stand.state(rig.clock.now()) in (StandState.IDLE, StandState.FAULT)
        recording = read_recording(outcome.recording)
        assert outcome.status == "fault" and not recording.complete and recording.status == "fault"
        # What came before the fault is kept.
        assert FAULT_AT_S - 1.0 < recording_to_run(recording).t[-1] < TRAJECTORY.duration_s - 2.0
        return outcome, module

    yield run
    for device in (stand, module):
        try:
            device.close()
        except Exception:  # a device whose link is gone closes as well as it can
            pass
    host.close()


def test_a_stream_that_stops_stops_the_stand_and_keeps_the_recording(run_with_fault):
    outcome, _ = run_with_fault(lambda board: setattr(board, "mute", True))
    assert outcome.message.startswith("stream: nothing received for 1 s (the device stopped answering)")


def test_garbage_beyond_the_tolerance_stops_the_stand_and_keeps_the_recording(run_with_fault):
    outcome, module = run_with_fault(lambda board: board.garbage_next(3))
    assert outcome.message.startswith("stream: 3 garbage frames or lines (2 tolerated)")
    assert module.garbage_frames >= 3
