"""The session's engine without a window: a whole calibration, step by step, on the simulated devices
in instant mode, checked against the simulator's truth; and the same engine in its own process."""
import math
import time

import numpy as np
import pytest

import triadcal.plugins.level_manual.plugin as level_manual_plugin
import triadcal.plugins.sim.plugin as sim_plugin
from triadcal.app.session.engine import Engine, EngineSpec
from triadcal.app.session.engine_process import EngineProcess
from triadcal.app.session.job_listener import ControlledListener
from triadcal.app.session.profile import DeviceChoice
from triadcal.app.session.settings import SessionSettings
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.simulate import preset
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.manager import load_plugins

SIM = {"preset": "table4-exp1", "seed": 3, "sample_rate_hz": 200.0}
CHOICES = {"stand": DeviceChoice("sim", dict(SIM, angle_rate_hz=200.0)), "module": DeviceChoice("sim", dict(SIM)),
           "level": DeviceChoice("sim", dict(SIM))}


class Listener(ControlledListener):
    """A job's listener that keeps what it was told."""

    def __init__(self):
        super().__init__()
        self.messages, self.phases, self.estimates, self.samples = [], [], [], 0

    def on_samples(self, t_s, angles_rad, outputs):
        self.samples += len(t_s)

    def on_estimate(self, snapshot):
        self.estimates.append(snapshot)

    def on_message(self, text):
        self.messages.append(text)

    def on_phase(self, name):
        self.phases.append(name)


@pytest.fixture
def spec(tmp_path):
    plugins = load_plugins(discover=False, extra={"sim": sim_plugin, "level_manual": level_manual_plugin})
    return EngineSpec.of(plugins, tmp_path / "recordings", tmp_path / "history.sqlite")


def errors_in_sigma(result: CalibrationResult, truth: CalibrationResult, names):
    values, sigma, true = result.flat(), result.flat_sigma(), truth.flat()
    return {n: abs(values[n] - true[n]) / sigma[n] for n in names}


def test_a_whole_session_step_by_step_meets_the_truth_and_saves(spec, tmp_path):
    engine, listener = Engine(spec), Listener()
    summary = engine.connect(listener, CHOICES, True)
    assert summary.sample_rate_hz == 200.0 and summary.has_level and summary.limits.peak_rate_rad_s > 0
    check = engine.check_streams(listener, 2.0, (174.0,) * 3)
    assert not check.problems(summary.sample_rate_hz) and np.allclose(check.noise_mg, 15.0, rtol=0.2)
    assert engine.move(listener, 0.0, 0.0) == pytest.approx((0.0, 0.0), abs=1e-3)
    engine.move(listener, math.pi / 2, 0.0)
    settings = SessionSettings(operator="A. Tester", serial="SN 5", levelled_within_arcmin=2.0)
    settings.level_check = engine.read_level(listener)
    truth = preset("table4-exp1", np.random.default_rng(3)).truth
    assert settings.level_check.delta_psi_minus_delta_lambda2_arcmin == pytest.approx(
        math.degrees(truth.stand.level_check) * 60, abs=2.0)
    settings.static_plan, settings.dynamic_law = StaticPlan.standard(6, dwell_s=8.0), HarmonicLaw(oscillation_s=60.0)
    needed, comparison = engine.plan_check(listener, settings, settings.dynamic_law, None, 15.0, propose=False)
    assert needed is None and comparison.seed.law == settings.dynamic_law

    session = engine.calibrate(listener, settings)
    assert set(session.results) == {"static", "dynamic", "static corrected"}
    assert listener.phases == ["static procedure", "dynamic procedure"] and listener.estimates
    dynamic, true = session.results["dynamic"], truth.as_result()
    worst = max(errors_in_sigma(dynamic, true, ("K_x", "W0_z", "alpha_y", "delta_psi", "dR_x")).values())
    assert worst < 4.0
    assert all(directory.is_dir() for directory in session.recordings.values())

    written = engine.save(listener, tmp_path / "saved", settings, "dynamic",
                          {"calibration": True, "report": False, "recording": True, "history": True}, "SDA-15")
    names = {p.name for p in written}
    assert {"SN_5.cal.json", "SN_5-dynamic-result.json", "SN_5-static-run.csv", "SN_5-dynamic-track.csv"} <= names
    calibration = CalibrationFile.load(tmp_path / "saved" / "SN_5.cal.json")
    assert calibration.record.serial == "SN 5" and calibration.result.flat() == dynamic.flat()
    engine.close()
    assert engine.devices is None


def test_a_step_before_connect_says_what_to_do(spec):
    with pytest.raises(RuntimeError, match="not connected: connect them first"):
        Engine(spec).check_streams(Listener(), 1.0, (174.0,) * 3)


def test_the_engine_in_its_own_process_runs_the_same_steps(spec):
    """As the window runs it: every call in the worker process, reported by events."""
    process = EngineProcess(Engine, spec)
    try:
        outcomes = []
        for method, args in (("connect", (CHOICES, True)), ("check_streams", (1.0, (174.0,) * 3)),
                             ("move", (0.0, 0.0))):
            process.call(method, *args)
            deadline = time.monotonic() + 120.0
            while process.busy:
                assert time.monotonic() < deadline
                outcomes += [e for e in process.poll() if e.kind in ("succeeded", "failed", "died")]
                time.sleep(0.01)
            outcomes += [e for e in process.poll() if e.kind in ("succeeded", "failed", "died")]
        assert [e.kind for e in outcomes] == ["succeeded"] * 3, outcomes
        assert outcomes[0].payload[0].describe() == "stand: sim, module: sim, level: sim"
        assert outcomes[1].payload[0].output_rate_hz == pytest.approx(200.0, rel=1e-3)
    finally:
        process.close()


class AbortingListener(Listener):
    """Aborts at the third progress report, as the operator's Abort does."""

    def __init__(self):
        super().__init__()
        self.reports = 0

    def on_progress(self, elapsed_s, total_s, unit="s"):
        self.reports += 1
        if self.reports == 3:
            self.abort()


def test_an_abort_mid_run_stops_the_stand_and_keeps_the_recording_marked_incomplete(spec):
    from triadcal.app.recording.reader import read_recording
    from triadcal.app.session.job_listener import JobAborted
    from triadcal.plugins.api import StandState

    engine = Engine(spec)
    engine.connect(Listener(), CHOICES, True)
    settings = SessionSettings(serial="SN-7", dynamic_law=HarmonicLaw(oscillation_s=30.0))
    with pytest.raises(JobAborted):
        engine.calibrate(AbortingListener(), settings)
    assert engine.devices.stand.status().state == StandState.IDLE
    recording = next(spec.recording_root.glob("*/dynamic"))
    assert not read_recording(recording).complete
    engine.close()
