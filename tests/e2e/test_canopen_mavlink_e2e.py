"""End to end on the devices labs buy: the CANopen stand (two CiA 402 drives), the CiA 410
inclinometer for the extra step and a flight controller's IMU over MAVLink, each driven by
its plugin against its emulator on the links they serve (both CANopen devices on one
python-can virtual bus, MAVLink over UDP on 127.0.0.1), all on one rig. A short dynamic
session, recorded, read back and calibrated in the IMU's own units (m/s^2), must recover
the rig's truth within 4 sigma.

Simulated time runs 3 times faster than real time (the CANopen stand's SYNCs at 25 Hz: 75 a
real second, which a loaded machine keeps up with), so the 15 s session takes 5 s.
"""
import uuid
from dataclasses import replace

import numpy as np

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import DEG
from triadcal.estimator.simulate import preset, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import DeviceContext
from triadcal.plugins.can_bus import open_bus
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.manager import load_plugins

TIME_SCALE = 3.0
RATE_HZ = 100.0
SESSION = HarmonicLaw(A1_rad=140 * DEG, T1_s=15.0, A2_rad=50 * DEG, T2_s=6.0, still_s=3.0, oscillation_s=12.0,
                      ramp_s=3.0)  # within the emulated drives' 90 deg/s


def test_dynamic_session_on_the_canopen_stand_and_inclinometer_and_a_mavlink_imu(tmp_path):
    config = with_overrides(replace(preset("table4-exp1", np.random.default_rng(1)), trajectory=SESSION),
                            sample_rate_hz=RATE_HZ)
    channel = f"triadcal-e2e-{uuid.uuid4().hex[:8]}"
    clock = SimClock(TIME_SCALE)
    plugins = load_plugins()  # through the entry points, like any third-party plugin
    on_the_bus = {"interface": "virtual", "channel": channel}
    with serve(["stand-canopen", "level-canopen", "module-mavlink"], config, np.random.default_rng(1), link="udp",
               clock=clock, can_bus=lambda: open_bus("virtual", channel)) as served:
        context = DeviceContext(clock=clock)
        # The stand stamps its readings with its SYNCs on the session's clock; the vehicle with its
        # own clock, here the rig's, mapped onto the session's by its fastest arrivals.
        stand = plugins.registry.get("stand", "stand-canopen").create(context, sync_hz=25.0, **on_the_bus)
        level = plugins.registry.get("level", "level-canopen").create(context, settle_s=0.5, **on_the_bus)
        module = plugins.registry.get("module", "mavlink").create(context, rate_hz=RATE_HZ,
                                                                  url=served.addresses["module-mavlink"])
        vehicle = served.emulators["module-mavlink"]
        stand.open()
        module.open()
        try:
            meta = replace(served.rig.virtual.meta(None), K_nominal_mV_per_g=(module.nominal_per_g,) * 3,
                           W0_nominal_mV=(0.0,) * 3, output_unit=module.unit)
            outcome = ProcedureRunner(stand, module, SESSION, clock=clock, recorder=Recorder(tmp_path, meta=meta),
                                      level=level, poll_interval_s=0.01, data_timeout_s=25.0).run()
        finally:
            stand.close()
            module.close()
    assert outcome.status == "complete", outcome.message
    assert outcome.lost_angles == 0 and outcome.lost_outputs == 0 and module.bad_messages == 0
    run = recording_to_run(read_recording(outcome.recording))
    assert run.meta.extra["recording"]["devices"]["level"]["plugin"] == "level_canopen"
    # On a loaded machine the stand's SYNC thread falls behind the clock, and the recording ends
    # when the stand's plan does, before the last readings: most of the session, all of it consistent.
    assert run.meta.output_unit == "counts" and run.samples > 0.7 * SESSION.duration_s * RATE_HZ

    result = calibrate_dynamic(run)
    truth = config.truth.as_result().values.flat()
    scale = vehicle.scale_per_mV["HIGHRES_IMU"]  # the truth in m/s^2, as the vehicle sends it
    zero = np.asarray(config.W0_nominal)
    for i, axis in enumerate("xyz"):
        truth[f"K_{axis}"] *= scale[i]
        truth[f"W0_{axis}"] = (truth[f"W0_{axis}"] - zero[i]) * scale[i]
    got, sigma = result.values.flat(), result.sigma.flat()
    compared = [name for name in truth if name in got and np.isfinite(sigma.get(name, np.nan)) and sigma[name] > 0]
    assert {"K_x", "W0_z", "delta_psi", "dR_x"} <= set(compared), compared
    errors = {name: (got[name] - truth[name]) / sigma[name] for name in compared}
    assert max(abs(e) for e in errors.values()) < 4.0, {k: round(v, 2) for k, v in errors.items()}
