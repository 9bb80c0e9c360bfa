"""Faults of a run through the real drivers and their emulators, with the procedure runner
and the recorder: each gives a clear message, the stand is commanded to stop, and the
recording is kept and marked incomplete."""
import re
import threading

import numpy as np
import pytest

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.model import DEG
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import DeviceContext, StandLimits, StandState
from triadcal.plugins.can_bus import open_bus
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.module_serial import plugin as module_serial
from triadcal.plugins.stand_can import plugin as stand_can
from triadcal.plugins.stand_canopen import plugin as stand_canopen
from triadcal.plugins.stand_serial import plugin as stand_serial

TIME_SCALE = 20.0
TRAJECTORY = HarmonicLaw(A1_rad=90 * DEG, T1_s=10.0, A2_rad=30 * DEG, T2_s=6.0, still_s=1.0, oscillation_s=29.0,
                         ramp_s=4.0)
FAULT_AT_S = 2.0  # run time at which the fault strikes
TIMEOUT_S = 0.3  # the drivers' (real) timeout; the trajectory lasts 1.5 s of real time


class Session:
    """Emulated stand and module, their drivers from the plugins' factories, a runner and a recorder."""

    def __init__(self, stand_kind, rig_config, can_channel, tmp_path):
        clock = SimClock(TIME_SCALE)
        self.served = serve([stand_kind, "module-serial"], rig_config(noise_mg=15.0), np.random.default_rng(3),
                            clock=clock, can_bus=lambda: open_bus("virtual", can_channel))
        context = DeviceContext(clock=clock)
        module_url = self.served.addresses["module-serial"]
        self.module = module_serial.create(module_serial.SETTINGS.resolve({"url": module_url, "timeout_s": TIMEOUT_S}),
                                           context)
        if stand_kind == "stand-canopen":  # 10 SYNCs a second: 200 a real second at TIME_SCALE
            self.stand = stand_canopen.create(stand_canopen.SETTINGS.resolve(
                {"interface": "virtual", "channel": can_channel, "timeout_s": TIMEOUT_S, "sync_hz": 10.0}), context)
        elif stand_kind == "stand-can":
            self.stand = stand_can.create(stand_can.SETTINGS.resolve({"interface": "virtual", "channel": can_channel,
                                           "timeout_s": TIMEOUT_S}), context)
        else:
            self.stand = stand_serial.create(stand_serial.SETTINGS.resolve({"url": self.served.addresses[stand_kind],
                                              "timeout_s": TIMEOUT_S}), context)
        self.stand.open()
        self.module.open()
        self.stand_emulator = self.served.emulators[stand_kind]
        self.module_emulator = self.served.emulators["module-serial"]
        self.abort = threading.Event()
        self.runner = ProcedureRunner(self.stand, self.module, TRAJECTORY, clock=clock, abort=self.abort,
                                      recorder=Recorder(tmp_path / "run", meta=self.served.rig.virtual.meta(None)),
                                      poll_interval_s=0.01, data_timeout_s=20.0)

    def run(self, fault):
        """Runs the trajectory; `fault()` is called once, when the run time passes FAULT_AT_S."""
        struck = []

        def on_chunk(chunk):
            if not struck and len(chunk) and chunk.t_s[-1] > FAULT_AT_S:
                struck.append(chunk.t_s[-1])
                fault()

        self.runner.subscribe(on_chunk)
        return self.runner.run()

    def close(self):
        for device in (self.stand, self.module):
            try:
                device.close()
            except Exception:  # a device whose link is gone closes as well as it can
                pass
        self.served.close()


@pytest.fixture
def session(rig_config, can_channel, tmp_path):
    sessions = []

    def make(stand_kind="stand-serial"):
        sessions.append(Session(stand_kind, rig_config, can_channel, tmp_path))
        return sessions[-1]

    yield make
    for s in sessions:
        s.close()


def assert_stopped_and_kept_incomplete(s, outcome, status="fault"):
    assert outcome.status == status
    commands = s.stand_emulator.commands
    assert "STOP" in commands[[c in ("HARM", "RUN_HARMONIC") for c in commands].index(True):]  # after the start
    now = s.served.rig.clock.now()
    assert s.served.rig.stand.state(now) in (StandState.IDLE, StandState.FAULT)  # not running the trajectory any more
    recording = read_recording(outcome.recording)
    assert not recording.complete and recording.status == status
    run = recording_to_run(recording)
    assert run.meta.extra["recording"]["complete"] is False
    assert FAULT_AT_S - 1.0 < run.t[-1] < TRAJECTORY.duration_s - 2.0  # what came before the fault is kept
    return run


def test_a_module_that_stops_answering(session):
    s = session()
    outcome = s.run(lambda: setattr(s.module_emulator, "mute", True))
    assert outcome.message.startswith("module-serial: nothing received for 0.3 s (the device stopped answering)")
    assert_stopped_and_kept_incomplete(s, outcome)


def test_a_stand_that_stops_answering_still_gets_the_stop(session):
    s = session()
    outcome = s.run(lambda: setattr(s.stand_emulator, "mute", True))
    assert outcome.message.startswith("stand-serial")  # its telemetry or its STATUS reply, whichever first
    assert "(the device stopped answering)" in outcome.message
    assert "the stop command to the stand failed too (DeviceTimeout: stand-serial STOP: no reply" in outcome.message
    assert s.stand_emulator.commands[-1] == "STOP"  # sent; the mute stand did not confirm it
    s.stand_emulator.mute = False
    assert_stopped_and_kept_incomplete(s, outcome)


def test_a_stand_that_disconnects(session):
    s = session()
    outcome = s.run(s.stand_emulator.disconnect)
    assert outcome.status == "fault"
    assert outcome.message.startswith("stand-serial: the link to socket://127.0.0.1:")
    assert "the stop command to the stand failed too (DeviceDisconnected" in outcome.message  # the operator is told
    assert s.served.rig.stand.state(s.served.rig.clock.now()) == StandState.IDLE  # the stand's own link watchdog
    recording = read_recording(outcome.recording)
    assert not recording.complete and recording.status == "fault"
    assert len(recording.angles) > 0 and len(recording.outputs) > 0


def test_a_corrupt_frame_from_the_module(session):
    s = session()
    outcome = s.run(lambda: s.module_emulator.corrupt_next(1))
    assert "module-serial: frame with a bad CRC from the module" in outcome.message
    assert_stopped_and_kept_incomplete(s, outcome)


def test_a_command_outside_the_stands_limits(session):
    s = session()
    s.served.rig.stand.limits = StandLimits(20 * DEG, 120 * DEG)  # the stand is slower than it said at open()
    outcome = s.run(lambda: None)
    assert outcome.status == "fault"
    assert outcome.message.startswith("stand-serial: HARM refused: E11 peak rate")
    assert s.stand_emulator.commands[-1] == "STOP"
    recording = read_recording(outcome.recording)
    assert not recording.complete and recording.status == "fault"


def test_the_operators_abort(session):
    s = session()
    outcome = s.run(s.abort.set)
    assert outcome.message.startswith("aborted by the operator")
    assert_stopped_and_kept_incomplete(s, outcome, status="aborted")


def test_a_can_stand_that_falls_silent(session):
    s = session("stand-can")
    outcome = s.run(lambda: setattr(s.stand_emulator, "mute", True))
    assert outcome.message.startswith("stand-can: nothing received for 0.3 s")
    assert "the stop command to the stand failed too (DeviceTimeout" in outcome.message
    s.stand_emulator.mute = False
    assert_stopped_and_kept_incomplete(s, outcome)


def test_a_can_stand_drive_fault(session):
    s = session("stand-can")
    outcome = s.run(lambda: s.stand_emulator.inject_fault(0x02))
    # From the EMCY frame ("stand-can: the stand reports fault 0x02 (following error)") or from the
    # fault state of the status ("stand fault: 0x02 following error"), whichever the runner sees first.
    assert re.search(r"fault:? 0x02 \(?following error", outcome.message), outcome.message
    assert_stopped_and_kept_incomplete(s, outcome)


def assert_drives_stopped_and_kept_incomplete(s, outcome):
    """Both drives out of operation (quick stop or fault), the rig holding, the recording kept."""
    assert outcome.status == "fault"
    states = [drive.state for drive in s.stand_emulator.drives]
    assert all(state in ("quick stop active", "fault") for state in states), states
    rig = s.served.rig
    assert rig.stand.state(rig.clock.now()) == StandState.IDLE  # holding, no longer following set-points
    recording = read_recording(outcome.recording)
    assert not recording.complete and recording.status == "fault"
    run = recording_to_run(recording)
    assert FAULT_AT_S - 1.0 < run.t[-1] < TRAJECTORY.duration_s - 2.0  # what came before the fault is kept


def test_a_canopen_drive_sends_an_emcy(session):
    s = session("stand-canopen")
    outcome = s.run(lambda: s.stand_emulator.inject_emcy(1, 0x8611))
    assert "stand-canopen: the lambda2 drive (node 34) sent EMCY 0x8611 following error (error register 0x01): " \
           "both axes quick-stopped" in outcome.message, outcome.message
    assert [d.state for d in s.stand_emulator.drives] == ["quick stop active", "fault"]
    assert_drives_stopped_and_kept_incomplete(s, outcome)


def test_a_canopen_drives_heartbeat_is_lost(session):
    s = session("stand-canopen")
    outcome = s.run(s.stand_emulator.disconnect)
    assert re.search(r"stand-canopen: heartbeat of the lambda\d drive \(node 3[34]\) lost for more than 0.3 s",
                     outcome.message), outcome.message
    recording = read_recording(outcome.recording)
    assert not recording.complete and recording.status == "fault" and len(recording.angles) > 0


@pytest.mark.parametrize("fault, reported", [("following_error", "following error (statusword 0x2237)"),
                                             ("trip_limit_switch", "internal limit active (limit switch")])
def test_a_canopen_drives_statusword_reports_a_problem(session, fault, reported):
    s = session("stand-canopen")
    outcome = s.run(lambda: getattr(s.stand_emulator, fault)(0))
    assert f"stand-canopen: the lambda1 drive (node 33) reports {reported}" in outcome.message, outcome.message
    assert_drives_stopped_and_kept_incomplete(s, outcome)
