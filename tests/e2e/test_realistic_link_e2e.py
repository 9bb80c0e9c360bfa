"""End to end over a realistic link: the serial stand and the serial module each sample and
stamp on a clock of their own (80 ppm fast, 40 ppm slow, from their own start readings),
their links deliver 6 ms and 4 ms late plus 2 ms of jitter (plugins.emulation.timing).
The dynamic procedure runs through the runner and the recorder; the recording is put on
the module's clock through each device's fitted clock map, and the dynamic filter must
find every parameter, the offset left over (the links' smallest latencies differ by 2 ms)
and no drift between the streams, each within 4 of its sigma.

Simulated time runs twice as fast as real time, so that the host's receive times, on
which the clock maps rest, are worth a fraction of a millisecond; the oscillation is cut
to 40 s (the sigmas are this run's, so the bound stays honest).
"""
from dataclasses import replace

import numpy as np

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import ARCMIN
from triadcal.estimator.runfile import LevelCheck
from triadcal.estimator.simulate import VirtualRig, preset, with_overrides
from triadcal.plugins.api import DeviceContext
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.emulation.timing import LinkTiming
from triadcal.plugins.manager import load_plugins

TIME_SCALE = 2.0
RATE_HZ = 200.0
SEED = 5
STAND_LINK = LinkTiming(latency_ms=6.0, jitter_ms=2.0, clock_error_ppm=80.0, clock_start_s=1234.5)
MODULE_LINK = LinkTiming(latency_ms=4.0, jitter_ms=2.0, clock_error_ppm=-40.0, clock_start_s=42.0)
# The angles of a row were read this long before its outputs: what no clock map can know.
TRUE_OFFSET_MS = STAND_LINK.latency_ms - MODULE_LINK.latency_ms


def test_dynamic_session_over_links_with_latency_jitter_and_clocks_of_their_own(tmp_path):
    config = preset("table4-exp1", np.random.default_rng(SEED))
    config = with_overrides(replace(config, trajectory=replace(config.trajectory, oscillation_s=40.0)),
                            sample_rate_hz=RATE_HZ)
    clock = SimClock(TIME_SCALE)
    plugins = load_plugins()
    with serve(["stand-serial", "module-serial"], config, np.random.default_rng(SEED), link="tcp", clock=clock,
               timing={"stand-serial": STAND_LINK, "module-serial": MODULE_LINK}) as served:
        context = DeviceContext(clock=clock)  # each device its own clock map
        stand = plugins.registry.get("stand", "stand-serial").create(context, url=served.addresses["stand-serial"])
        module = plugins.registry.get("module", "module-serial").create(context,
                                                                        url=served.addresses["module-serial"])
        stand.open()
        module.open()
        try:
            recorder = Recorder(tmp_path / "rec", meta=VirtualRig(config, np.random.default_rng(0)).meta(None))
            outcome = ProcedureRunner(stand, module, config.trajectory, clock=clock, recorder=recorder,
                                      level_check=LevelCheck(config.truth.stand.level_check / ARCMIN, 0.5),
                                      poll_interval_s=0.01, data_timeout_s=25.0).run()
        finally:
            stand.close()
            module.close()
    assert outcome.status == "complete", outcome.message
    run = recording_to_run(read_recording(outcome.recording))
    assert run.samples > 0.95 * config.trajectory.duration_s * RATE_HZ
    result = calibrate_dynamic(run)
    truth = config.truth.as_result(timing=(TRUE_OFFSET_MS, 0.0)).flat()
    values, sigma = result.flat(), result.flat_sigma()
    errors = {k: (values[k] - truth[k]) / sigma[k] for k in values if values[k] is not None and k in truth}
    assert {"offset_ms", "drift_ppm", "W0_x", "delta_psi"} <= set(errors)
    worst = sorted(errors, key=lambda k: -abs(errors[k]))[:4]
    assert abs(errors[worst[0]]) < 4.0, [(k, round(errors[k], 2)) for k in worst]
