"""End to end over a realistic link: `triadcal emulate stand-serial module-serial` in its own
process (so that the host's receive times do not wait for the emulator's work), its stand
and module each sampling and stamping on a clock of their own (80 ppm fast, 40 ppm slow,
from their own start readings), their links delivering 5 ms late plus 2 ms of jitter
(plugins.emulation.timing). The dynamic procedure runs through the runner and the
recorder; the recording is put on the module's clock through each device's fitted clock
map, and the dynamic filter must find every parameter within 4 of its sigma, the offset and
drift that the maps leave among them. Those depend on the host's load (its receive times
are what the maps rest on); their truth comes from the clocks the emulator prints.

Simulated time runs twice as fast as real time, so that the host's receive times, on
which the clock maps rest, are worth a fraction of a millisecond; the oscillation is cut
to 40 s (the sigmas are this run's, so the bound stays honest).
"""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.app.recording.reader import checked_stamps, on_module_time, read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import ARCMIN, LevelCheck
from triadcal.estimator.simulate import VirtualRig, preset, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import DeviceContext
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.manager import load_plugins

TIME_SCALE = 2.0
RATE_HZ = 200.0
PRESET, SEED = "table4-exp1", 5
LINK = ["--latency-ms", "5", "--jitter-ms", "2", "--stand-clock-ppm", "80", "--module-clock-ppm", "-40"]


def truth_config():
    config = preset(PRESET, np.random.default_rng(SEED))
    assert isinstance(config.trajectory, HarmonicLaw)
    return with_overrides(config, sample_rate_hz=RATE_HZ)


@pytest.fixture
def emulator_process(emulate):
    """The realistic emulators on two ptys in their own process (conftest.Emulating)."""
    return emulate("stand-serial", "module-serial", "--link", "pty", "--time-scale", str(TIME_SCALE),
                   "--rate-hz", str(RATE_HZ), "--preset", PRESET, "--seed", str(SEED), *LINK)


def timing_left_by_the_maps(recording, clocks) -> tuple[float, float]:
    """The offset (ms) and drift (ppm) of METHOD.md section 9 in the run built from this
    recording: each stand reading goes to the module time its fitted maps give; its true
    module time follows from the two device clocks; the difference is the lag o - d t of the
    angle rows behind the outputs (a line, since the maps and the clocks are lines)."""
    angles, _ = checked_stamps(recording.angles, 3)  # the rows the export maps (a clean link: all of them)
    outputs, _ = checked_stamps(recording.outputs, 4)
    t_angles, _, t0 = on_module_time(recording, angles, outputs)
    t_stand = angles[:, -2]
    true_module_time = clocks["module-serial"].device_time(clocks["stand-serial"].true_time(t_stand))
    slope, intercept = np.polyfit(t_angles - t0, t_angles - true_module_time, 1)
    return intercept * 1e3, -slope * 1e6


def test_dynamic_session_over_links_with_latency_jitter_and_clocks_of_their_own(emulator_process, tmp_path):
    config = truth_config()
    # The emulator runs the full law on its rig; the runner commands this shorter one (same truth).
    trajectory = replace(config.trajectory, oscillation_s=40.0)
    clock = SimClock(TIME_SCALE)
    plugins = load_plugins()
    context = DeviceContext(clock=clock)  # each device its own clock map
    addresses = emulator_process.addresses
    stand = plugins.registry.get("stand", "stand-serial").create(context, url=addresses["stand-serial"])
    module = plugins.registry.get("module", "module-serial").create(context, url=addresses["module-serial"])
    stand.open()
    module.open()
    try:
        recorder = Recorder(tmp_path / "rec", meta=VirtualRig(config, np.random.default_rng(0)).meta(None))
        outcome = ProcedureRunner(stand, module, trajectory, clock=clock, recorder=recorder,
                                  level_check=LevelCheck(config.truth.stand.level_check / ARCMIN, 0.5),
                                  poll_interval_s=0.01, data_timeout_s=25.0).run()
    finally:
        stand.close()
        module.close()
    assert outcome.status == "complete", outcome.message
    recording = read_recording(outcome.recording)
    run = recording_to_run(recording)
    assert run.samples > 0.95 * trajectory.duration_s * RATE_HZ
    result = calibrate_dynamic(run)
    offset_ms, drift_ppm = timing_left_by_the_maps(recording, emulator_process.clocks)
    truth = {**config.truth.as_result().flat(), "offset_ms": offset_ms, "drift_ppm": drift_ppm}
    values, sigma = result.flat(), result.flat_sigma()
    errors = {k: (values[k] - truth[k]) / sigma[k] for k in values if values[k] is not None and k in truth}
    assert {"W0_x", "delta_psi", "dR_z", "offset_ms", "drift_ppm"} <= set(errors)
    worst = sorted(errors, key=lambda k: -abs(errors[k]))[:4]
    assert abs(errors[worst[0]]) < 4.0, [(k, round(errors[k], 2)) for k in worst]
