"""HIGHRES_IMU's temperature from the emulated vehicle through the MAVLink module, the recorder
and the export into a run's temp_C (issue 26)."""
import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from triadcal.estimator.runfile import read_run
from triadcal.estimator.simulate import with_overrides
from triadcal.plugins.emulation.rig import EmulatedRig, SimClock
from triadcal.plugins.module_mavlink import protocol as p

from .vehicle_run import recorded_and_exported, vehicle_blocks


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
    blocks = vehicle_blocks(rig, clock)
    assert all(b.temp_C is not None for b in blocks)
    recorded_and_exported(blocks, tmp_path)
    run = read_run(tmp_path / "run.csv")
    t_device = np.concatenate([b.t_device_s for b in blocks])  # the vehicle's time_usec: the rig's time
    truth = 25.0 + t_device  # warming 1 deg C a second from 25 deg C
    assert run.samples == len(t_device)
    assert run.temp_C == pytest.approx(np.interp(run.t, t_device - t_device[0], truth), abs=1 / 32 + 0.05)
