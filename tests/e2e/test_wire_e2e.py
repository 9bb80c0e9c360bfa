"""End to end over the wire: the dynamic procedure with the real drivers against their
emulators, recorded, read back and calibrated; the emulator's truth must come back.

1. `triadcal emulate stand-serial module-serial` runs as its own process on two ptys;
   the serial drivers, found through the `triadcal.plugins` entry points, talk to it.
2. The CAN stand on python-can's virtual bus (in-process: the virtual bus does not
   cross processes) with the serial module over a TCP socket.

Both emulators run simulated time 25 times faster than real time, so the 100 s
procedure of METHOD.md section 5 takes 4 s; the runner's clock runs at the same pace.
The emulators stamp on the rig's one clock over an exact link, and the context and the
recording say so (one_device_clock): at that pace the host's receive times are worth tens
of ms, too little for fitting each device's clock map.
"""
import uuid

import numpy as np
import pytest

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import ARCMIN, DEG, LevelCheck
from triadcal.estimator.simulate import VirtualRig, preset, with_overrides
from triadcal.plugins.api import DeviceContext
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.manager import load_plugins

TIME_SCALE = 25.0
# The CAN emulators run in the test's own process and share its GIL with the drivers: a slower
# pace, so that a thread held up for a while under load stays inside the drivers' 1 s timeouts.
CAN_TIME_SCALE = 10.0
CANOPEN_TIME_SCALE = 5.0
RATE_HZ = 200.0
PRESET, SEED = "table4-exp1", 0

# What "recovered" means here, at 200 Hz with 15 mg of noise per sample (the Cramer-Rao
# bound at 200 Hz is about sqrt(5) times METHOD.md's 1 kHz figures): a link that skewed the
# angle and output time stamps by 1 ms, or lost the scaling, misses these by far.
TOLERANCE = {"W0_mV": 0.2, "K_mV_per_g": 0.15, "misalignment_arcmin": 5.0, "stand_arcmin": 3.0, "delta_R_mm": 8.0}


def truth_config():
    return with_overrides(preset(PRESET, np.random.default_rng(SEED)), sample_rate_hz=RATE_HZ)


def run_procedure(stand, module, config, clock, directory, one_device_clock=True):
    """The dynamic procedure through the runner and the recorder; the recording as a run."""
    stand.open()
    module.open()
    try:
        level = LevelCheck(config.truth.stand.level_check / ARCMIN, 0.5)  # the extra step, read by the operator
        recorder = Recorder(directory, meta=VirtualRig(config, np.random.default_rng(0)).meta(None),
                            one_device_clock=one_device_clock)
        outcome = ProcedureRunner(stand, module, config.trajectory, clock=clock, recorder=recorder, level_check=level,
                                  poll_interval_s=0.01, data_timeout_s=25.0).run()
    finally:
        stand.close()
        module.close()
    assert outcome.status == "complete", outcome.message
    assert outcome.lost_angles == 0 and outcome.lost_outputs == 0
    recording = read_recording(outcome.recording)
    assert recording.complete
    return recording_to_run(recording)


def assert_truth_recovered(run, config):
    assert run.samples > 0.95 * config.trajectory.duration_s * RATE_HZ
    assert run.duration_s > config.trajectory.duration_s - 2.0
    result = calibrate_dynamic(run)
    truth = config.truth.as_result().values
    got = result.values
    errors = {
        "W0_mV": np.subtract(got.W0_mV, truth.W0_mV),
        "K_mV_per_g": np.subtract(got.K_mV_per_g, truth.K_mV_per_g),
        "misalignment_arcmin": [got.misalignment_arcmin[k] - v for k, v in truth.misalignment_arcmin.items()],
        "stand_arcmin": [got.stand[k] - truth.stand[k] for k in ("delta_psi_arcmin", "delta_theta_c_arcmin")],
        "delta_R_mm": np.subtract(got.delta_R_mm, truth.delta_R_mm),
    }
    for name, error in errors.items():
        assert np.abs(error).max() < TOLERANCE[name], f"{name}: error {np.round(error, 3)} exceeds {TOLERANCE[name]}"


@pytest.fixture
def emulator_process(emulate):
    """`triadcal emulate` on two ptys in its own process; returns {device: pty path}."""
    emulating = emulate("stand-serial", "module-serial", "--link", "pty",
                        "--time-scale", str(TIME_SCALE), "--rate-hz", str(RATE_HZ), "--preset", PRESET,
                        "--seed", str(SEED),
                        # an exact link on one clock: at 25x real time, the host's receive times are worth
                        # tens of ms (see test_realistic_link_e2e.py for devices with clocks of their own)
                        "--latency-ms", "0", "--jitter-ms", "0", "--stand-clock-ppm", "0", "--module-clock-ppm", "0")
    assert not emulating.clocks  # every device on the rig's clock
    return emulating.addresses


def test_dynamic_procedure_over_ptys_with_the_emulator_in_its_own_process(emulator_process, tmp_path):
    plugins = load_plugins()  # the wire plugins come through the entry points, like any third-party one
    context = DeviceContext(clock=SimClock(TIME_SCALE), one_device_clock=True)
    stand = plugins.registry.get("stand", "stand-serial").create(context, url=emulator_process["stand-serial"])
    module = plugins.registry.get("module", "module-serial").create(context, url=emulator_process["module-serial"])
    config = truth_config()
    run = run_procedure(stand, module, config, context.clock, tmp_path / "serial")
    assert run.meta.extra["recording"]["devices"]["stand"]["model"] == "EMU-2AX"
    assert_truth_recovered(run, config)


def run_on_the_virtual_bus(stand_kind, config, time_scale, directory, **stand_settings):
    """The procedure with a CAN stand's emulator on a virtual bus and the serial module over
    TCP; the run, the recording's raw angle readings and the rig's motion at their stamps."""
    channel = f"triadcal-e2e-{uuid.uuid4().hex[:8]}"
    clock = SimClock(time_scale)
    plugins = load_plugins()
    from triadcal.plugins.can_bus import open_bus
    with serve([stand_kind, "module-serial"], config, np.random.default_rng(SEED), link="tcp", clock=clock,
               can_bus=lambda: open_bus("virtual", channel)) as served:
        context = DeviceContext(clock=clock, one_device_clock=True)
        stand = plugins.registry.get("stand", stand_kind).create(context, interface="virtual", channel=channel,
                                                                **stand_settings)
        module = plugins.registry.get("module", "module-serial").create(context, url=served.addresses["module-serial"])
        run = run_procedure(stand, module, config, clock, directory)
        angles = read_recording(directory).angles
        return run, angles, served.rig.timeline.evaluate(angles[:, 0]).angle


def test_dynamic_procedure_with_the_can_stand_on_the_virtual_bus(tmp_path):
    config = truth_config()
    run, _, _ = run_on_the_virtual_bus("stand-can", config, CAN_TIME_SCALE, tmp_path / "can")
    assert_truth_recovered(run, config)


def test_dynamic_procedure_with_the_canopen_stand_on_the_virtual_bus(tmp_path):
    """Two CiA 402 drives (canopen LocalNodes) following the law in cyclic synchronous position
    mode; the host's SYNCs at 25 Hz of simulated time, CANOPEN_TIME_SCALE times real time
    (125 a real second: what a loaded 2-core machine keeps up with in Python)."""
    config = truth_config()
    run, angles, truth = run_on_the_virtual_bus("stand-canopen", config, CANOPEN_TIME_SCALE, tmp_path / "canopen",
                                                sync_hz=25.0)
    # Each reading (stamped with its SYNC) is where the drives were, the motion the module felt.
    assert np.abs(angles[:, 1:3] - truth).max() < 0.001 * DEG
    assert np.ptp(run.angles_rad[:, 0]) > 0.9 * 2 * config.trajectory.A1_rad  # the law's swing was run
