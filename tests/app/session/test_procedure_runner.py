"""The procedure runner on the simulated devices: complete runs against the truth, and every fault."""
from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner, RunStatus
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.api import DeviceContext, ManualClock, StandState
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.sim import plugin as sim_plugin

SHORT_LAW = HarmonicLaw(still_s=2.0, oscillation_s=12.0)  # inside the 15 s ramp: below 75 deg/s


@pytest.fixture(scope="module")
def registry():
    return load_plugins(discover=False, extra={"sim": sim_plugin}).registry


def rig(registry, stand=None, module=None, **settings):
    context = DeviceContext(clock=ManualClock(), instant=True)
    s = registry.get("stand", "sim").create(context, **settings, **(stand or {}))
    m = registry.get("module", "sim").create(context, **settings, **(module or {}))
    s.open(), m.open()
    return context, s, m


def test_a_static_run_is_recorded_and_calibrates_to_the_truth(registry, tmp_path):
    context, stand, module = rig(registry, preset="static-12", noise_mg=5.0)
    plan = StaticPlan.standard(12, dwell_s=10.0)
    recorder = Recorder(tmp_path / "rec", settings={"procedure": "static"}, plugins={"sim": "0.1.0"})
    level = registry.get("level", "sim").create(context, preset="static-12", noise_mg=5.0)
    chunks = []
    runner = ProcedureRunner(stand, module, plan, clock=context.clock, recorder=recorder, level=level)
    runner.subscribe(chunks.append)
    outcome = runner.run()
    assert outcome.status == RunStatus.COMPLETE, outcome.message
    assert outcome.samples == sum(len(c) for c in chunks) == pytest.approx(100 * plan.duration_s, abs=2)
    run = recording_to_run(read_recording(outcome.recording))
    assert run.meta.extra["recording"]["complete"] and run.meta.level_check is not None
    np.testing.assert_allclose(run.t, np.concatenate([c.t_s for c in chunks]))
    result = calibrate_static(run, nonlinearity=False)
    truth = stand.session.config.truth.as_result().values
    for name, value in result.values.flat().items():
        if name in truth.flat() and np.isfinite(value) and name[:2] in ("K_", "W0", "al", "be", "ga"):
            assert abs(value - truth.flat()[name]) < 5 * result.sigma.flat()[name], name


def test_a_dynamic_run_hands_out_the_law_at_the_sample_times(registry):
    context, stand, module = rig(registry)
    chunks = []
    runner = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock)
    runner.subscribe(chunks.append)
    outcome = runner.run()
    assert outcome.complete and outcome.duration_s == pytest.approx(SHORT_LAW.duration_s, abs=0.01)
    t = np.concatenate([c.t_s for c in chunks])
    angles = np.vstack([c.angles_rad for c in chunks])
    law = SHORT_LAW.evaluate(t).angle
    assert np.degrees(np.abs(angles - law).max()) * 3600 < 1.2  # the interpolation's bound at 100 Hz
    assert runner.stream.last_t_s == outcome.duration_s == t[-1]


def assert_stopped(stand, context, module):
    here = stand.status()
    assert here.state in (StandState.IDLE, StandState.FAULT)
    for _ in range(5):
        context.clock.advance(0.5)
    assert stand.status().angles_rad == here.angles_rad


def finished(outcome, status):
    recording = read_recording(outcome.recording)
    assert outcome.status == status and not recording.complete and recording.status == status
    assert recording.message == outcome.message
    return recording


def test_trajectory_outside_the_limits_fails_before_anything_moves(registry, tmp_path):
    context, stand, module = rig(registry, stand={"peak_rate_deg_s": 20.0})
    outcome = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock, recorder=Recorder(tmp_path / "r")).run()
    assert "exceeds the stand's 20.0 deg/s" in outcome.message
    recording = finished(outcome, RunStatus.FAULT)
    assert len(recording.outputs) == 0 and stand.status().state == StandState.IDLE


def test_operator_abort_stops_the_stand_and_keeps_the_recording(registry, tmp_path):
    context, stand, module = rig(registry)
    abort = threading.Event()
    runner = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock, recorder=Recorder(tmp_path / "r"),
                             abort=abort)
    runner.subscribe(lambda chunk: chunk.t_s[-1] > 5.0 and abort.set())
    outcome = runner.run()
    assert outcome.message == "aborted by the operator"
    recording = finished(outcome, RunStatus.ABORTED)
    assert 5.0 <= outcome.duration_s < 5.3 and len(recording.outputs) > 5000
    assert_stopped(stand, context, module)


def test_stand_fault_is_reported_and_the_stand_stopped(registry, tmp_path):
    context, stand, module = rig(registry, stand={"fault_at_s": 4.0})
    outcome = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock, recorder=Recorder(tmp_path / "r")).run()
    assert outcome.message == "stand fault: simulated servo fault on axis 1"
    finished(outcome, RunStatus.FAULT)
    assert 3.5 < outcome.duration_s <= 4.3  # the fault, seen at the next poll
    assert_stopped(stand, context, module)


def test_module_disconnect_is_reported_and_the_stand_stopped(registry, tmp_path):
    context, stand, module = rig(registry, module={"disconnect_at_s": 3.0})
    outcome = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock, recorder=Recorder(tmp_path / "r")).run()
    assert "simulated module: the link is gone" in outcome.message
    assert "stopping the module" not in outcome.message  # stop() after a disconnect is harmless
    recording = finished(outcome, RunStatus.FAULT)
    assert 2.4 <= recording.outputs[-1, 0] - recording.t0_host_s <= 3.0  # 3 s after module.start()
    assert_stopped(stand, context, module)


def test_a_module_that_stops_answering_times_out(registry, tmp_path):
    context, stand, module = rig(registry, module={"drop_probability": 1.0})  # nothing ever arrives
    outcome = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock, data_timeout_s=1.5,
                              recorder=Recorder(tmp_path / "r")).run()
    assert outcome.message.startswith("module: no samples for 1.") and "(timeout 1.5 s)" in outcome.message
    finished(outcome, RunStatus.FAULT)
    assert_stopped(stand, context, module)


def test_an_exception_in_a_subscriber_is_a_fault_not_a_crash(registry, tmp_path):
    context, stand, module = rig(registry)

    def broken(chunk):
        raise ZeroDivisionError("division by zero")

    runner = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock, recorder=Recorder(tmp_path / "r"))
    runner.subscribe(broken)
    outcome = runner.run()
    assert outcome.message == "unexpected error: ZeroDivisionError: division by zero"
    assert isinstance(outcome.error, ZeroDivisionError)
    finished(outcome, RunStatus.FAULT)


def test_a_failing_stop_command_is_named_in_the_message(registry):
    context, stand, module = rig(registry, stand={"fault_at_s": 1.0})

    def dead_link():
        raise OSError("port closed")

    stand.stop = dead_link
    outcome = ProcedureRunner(stand, module, SHORT_LAW, clock=context.clock).run()
    assert outcome.message.endswith("; the stop command to the stand failed too (OSError: port closed)")


def test_the_stand_moves_to_the_trajectory_start_first(registry):
    context, stand, module = rig(registry)
    plan = StaticPlan.standard(6, dwell_s=1.0, move_s=4.0)
    plan = replace(plan, positions_rad=plan.positions_rad[1:])  # starts at lambda1 = 180 deg
    outcome = ProcedureRunner(stand, module, plan, clock=context.clock).run()
    assert outcome.complete, outcome.message
    assert context.clock.now() > plan.duration_s + 1.0  # the move took time before t0


def test_real_pace_devices_and_lost_samples(registry, tmp_path):
    # Real pace: the devices only return what is due; the runner's sleep moves this test's clock.
    clock = ManualClock()
    context = DeviceContext(clock=clock, instant=False)
    stand = registry.get("stand", "sim").create(context)
    module = registry.get("module", "sim").create(context, drop_probability=0.02)
    stand.open(), module.open()
    polls = []
    runner = ProcedureRunner(stand, module, SHORT_LAW, clock=clock, recorder=Recorder(tmp_path / "r"),
                             sleep=lambda s: (polls.append(s), clock.advance(s)))
    outcome = runner.run()
    assert outcome.complete, outcome.message
    assert len(polls) == pytest.approx(SHORT_LAW.duration_s / 0.02, rel=0.05)
    expected = 1000 * SHORT_LAW.duration_s
    assert outcome.samples + outcome.lost_outputs == pytest.approx(expected, abs=25)
    assert 0.01 * expected < outcome.lost_outputs < 0.03 * expected
    run = recording_to_run(read_recording(outcome.recording))
    assert run.meta.extra["recording"]["lost_outputs"] == outcome.lost_outputs and run.samples == outcome.samples


def test_idle_before_the_move_shows_up_is_not_arrival(registry):
    context, stand, module = rig(registry)
    plan = StaticPlan.standard(6, dwell_s=1.0, move_s=4.0)
    plan = replace(plan, positions_rad=plan.positions_rad[1:])  # starts at lambda1 = 180 deg
    stand.move_to = lambda l1, l2: None  # accepted, but the stand stays idle where it is
    outcome = ProcedureRunner(stand, module, plan, clock=context.clock, move_timeout_s=3.0).run()
    assert outcome.status == RunStatus.FAULT
    assert "stand: did not reach the start position (180.00, 0.00) deg within 3.0 s" in outcome.message
