"""End to end over a realistic link: `triadcal emulate stand-serial module-serial` in its own
process (so that the host's receive times do not wait for the emulator's work), its stand
and module each sampling and stamping on a clock of their own (80 ppm fast, 40 ppm slow,
from their own start readings), their links delivering 5 ms late plus 2 ms of jitter
(plugins.emulation.timing). The dynamic procedure runs through the runner and the
recorder; the recording is put on the module's clock through each device's fitted clock
map, and the dynamic filter must find every parameter within 4 of its sigma, with the
offset and drift that the maps leave (they depend on the host's load) within what a
working map can leave.

Simulated time runs twice as fast as real time, so that the host's receive times, on
which the clock maps rest, are worth a fraction of a millisecond; the oscillation is cut
to 40 s (the sigmas are this run's, so the bound stays honest).
"""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import ARCMIN
from triadcal.estimator.runfile import LevelCheck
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
    """The realistic emulators on two ptys in their own process; returns {device: pty path}."""
    return emulate("stand-serial", "module-serial", "--link", "pty",
               "--time-scale", str(TIME_SCALE), "--rate-hz", str(RATE_HZ), "--preset", PRESET, "--seed", str(SEED),
               *LINK)


def test_dynamic_session_over_links_with_latency_jitter_and_clocks_of_their_own(emulator_process, tmp_path):
    config = truth_config()
    # The emulator runs the full law on its rig; the runner commands this shorter one (same truth).
    trajectory = replace(config.trajectory, oscillation_s=40.0)
    clock = SimClock(TIME_SCALE)
    plugins = load_plugins()
    context = DeviceContext(clock=clock)  # each device its own clock map
    stand = plugins.registry.get("stand", "stand-serial").create(context, url=emulator_process["stand-serial"])
    module = plugins.registry.get("module", "module-serial").create(context, url=emulator_process["module-serial"])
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
    run = recording_to_run(read_recording(outcome.recording))
    assert run.samples > 0.95 * trajectory.duration_s * RATE_HZ
    result = calibrate_dynamic(run)
    truth = config.truth.as_result().flat()
    values, sigma = result.flat(), result.flat_sigma()
    errors = {k: (values[k] - truth[k]) / sigma[k] for k in values if values[k] is not None and k in truth}
    assert {"W0_x", "delta_psi", "dR_z"} <= set(errors) and "offset_ms" not in errors
    worst = sorted(errors, key=lambda k: -abs(errors[k]))[:4]
    assert abs(errors[worst[0]]) < 4.0, [(k, round(errors[k], 2)) for k in worst]
    # What the clock maps leave, the filter finds: a few ms and tens of ppm, which wander with
    # the host's receive delays under load (-3.3 ms and -50 ppm seen at load 2.5; -0.5 ms and
    # +30 ppm at 1.7). Unmapped, the two clocks drift 120 ppm apart.
    offset, drift = values["offset_ms"], values["drift_ppm"]
    assert abs(offset) < 10.0 and abs(drift) < 100.0, (offset, drift)
