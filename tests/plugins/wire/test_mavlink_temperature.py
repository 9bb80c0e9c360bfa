"""HIGHRES_IMU's temperature from the emulated vehicle through the MAVLink module, the recorder
and the export into a run's temp_C (issue 26)."""
import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from triadcal.app.recording.reader import export_run
from triadcal.app.recording.recorder import Recorder
from triadcal.estimator.runfile import RunMeta, read_run
from triadcal.estimator.simulate import with_overrides
from triadcal.plugins.api import AngleBlock, DeviceContext
from triadcal.plugins.emulation.links import UdpLink
from triadcal.plugins.emulation.rig import EmulatedRig, EmulatorHost, SimClock
from triadcal.plugins.module_mavlink import plugin
from triadcal.plugins.module_mavlink import protocol as p
from triadcal.plugins.module_mavlink.emulator import ModuleMavlinkEmulator
from triadcal.plugins.testing import collect


def test_each_imu_message_gives_its_temperature_or_none():
    encoder = p.Encoder(1, 1)
    highres = mavlink.MAVLink_highres_imu_message(1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 31.5, 0x1007)
    scaled = mavlink.MAVLink_scaled_imu_message(1, 0, 0, 0, 0, 0, 0, 0, 0, 0, -250)
    silent = mavlink.MAVLink_raw_imu_message(1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    got = [p.imu_sample(p.Decoder().feed(encoder.encode(m))[0]).temp_C for m in (highres, scaled, silent)]
    assert got[:2] == [31.5, -2.5] and np.isnan(got[2])


def test_a_warming_vehicles_temperature_reaches_the_run(rig_config, tmp_path):
    clock = SimClock(5.0)
    config = with_overrides(rig_config(rate_hz=100.0), warming_C_per_h=3600.0)  # 1 deg C a second
    rig = EmulatedRig(config, np.random.default_rng(2), clock=clock)
    emulator = ModuleMavlinkEmulator(rig, UdpLink(), messages=("HIGHRES_IMU",))
    host = EmulatorHost(rig, [emulator]).start()
    recorder = Recorder(tmp_path / "rec", meta=RunMeta())
    try:
        module = plugin.create(plugin.SETTINGS.resolve({"url": emulator.link.url, "timeout_s": 1.0,
                                                        "rate_hz": 100.0}), DeviceContext(clock=clock))
        module.open()
        recorder.start()
        try:
            module.start()
            blocks = []
            collect(lambda: blocks.append(module.read_outputs()) or blocks[-1], lambda t, w: len(t) >= 200, 10.0, 0.01)
        finally:
            module.close()
    finally:
        host.close()
    assert all(b.temp_C is not None for b in blocks if len(b.t_s))
    for block in blocks:
        recorder.write_outputs(block)
    t_host = np.concatenate([b.t_s for b in blocks])
    recorder.write_angles(AngleBlock(np.linspace(t_host[0] - 1.0, t_host[-1] + 1.0, 50), np.zeros((50, 2))))
    recorder.finish(status="complete", message="done")
    export_run(tmp_path / "rec", tmp_path / "run.csv")
    run = read_run(tmp_path / "run.csv")
    t_device = np.concatenate([b.t_device_s for b in blocks])  # the vehicle's time_usec: the rig's time
    truth = 25.0 + t_device  # warming 1 deg C a second from 25 deg C
    assert run.samples == len(t_device)
    assert run.temp_C == pytest.approx(np.interp(run.t, t_device - t_device[0], truth), abs=1 / 32 + 0.05)
