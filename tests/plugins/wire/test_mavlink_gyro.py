"""HIGHRES_IMU's gyro (rad/s) from the emulated vehicle through the MAVLink module (deg/s), the live
stream, the recorder and the export into a run's gx_..gz_ columns with the nominal 1 per deg/s (issue 27)."""
import dataclasses
import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from triadcal.app.acquisition.stream import AcquisitionStream
from triadcal.app.recording.recorder import GYRO
from triadcal.estimator.gyro.runfile import read_gyro_run
from triadcal.estimator.gyro.simulate import true_rate_dps
from triadcal.plugins.api import AngleBlock, OutputBlock
from triadcal.plugins.emulation.rig import EmulatedRig, SimClock
from triadcal.plugins.module_mavlink import protocol as p

from .vehicle_run import recorded_and_exported, vehicle_blocks

TIME_SCALE = 5.0   # the rig's clock 5 times the wall's


def _decoded(msg):
    return p.imu_sample(p.Decoder().feed(p.Encoder(1, 1).encode(msg))[0])


def test_highres_imus_gyro_in_deg_s_only_where_its_fields_say_so():
    with_gyro = mavlink.MAVLink_highres_imu_message(1, 0, 0, 0, 0.5, -1.0, 2.0, 0, 0, 0, 0, 0, 0, 20.0, 0b111111)
    without = mavlink.MAVLink_highres_imu_message(1, 0, 0, 0, 0.5, -1.0, 2.0, 0, 0, 0, 0, 0, 0, 20.0, 0b000111)
    scaled = mavlink.MAVLink_scaled_imu_message(1, 0, 0, 0, 5, 5, 5, 0, 0, 0, 100)
    assert _decoded(with_gyro).gyro_dps == pytest.approx(tuple(math.degrees(v) for v in (0.5, -1.0, 2.0)))
    assert all(math.isnan(v) for m in (without, scaled) for v in _decoded(m).gyro_dps)


def _streamed(gyro_dps):
    stream, chunks = AcquisitionStream(0.0), []
    stream.subscribe(chunks.append)
    stream.feed_angles(AngleBlock(np.array([0.0, 1.0]), np.zeros((2, 2))))
    stream.feed_outputs(OutputBlock(np.array([0.2, 0.4, 0.6]), np.ones((3, 3)), gyro_dps=gyro_dps))
    stream.finish()
    return chunks


def test_the_stream_keeps_the_gyro_with_its_sample_and_none_without():
    gyro = np.arange(9.0).reshape(3, 3)
    chunks = _streamed(gyro)
    assert np.vstack([c.gyro_dps for c in chunks]).tolist() == gyro.tolist()
    assert np.vstack([c.outputs for c in chunks]).tolist() == [[1.0] * 3] * 3
    assert all(c.gyro_dps is None for c in _streamed(None)) and _streamed(None)


def test_the_vehicles_gyro_reaches_the_run_in_deg_s(rig_config, tmp_path):
    clock = SimClock(TIME_SCALE)
    config = rig_config(rate_hz=100.0)
    rig = EmulatedRig(config, np.random.default_rng(2), clock=clock)
    # the law from its first turn, started with the stream: the platter turns while it is recorded
    blocks = vehicle_blocks(rig, clock, on_start=lambda: rig.stand.run_trajectory(
        clock.now(), dataclasses.replace(config.trajectory, still_s=0.0)))
    assert all(b.gyro_dps is not None for b in blocks)
    t_device = np.concatenate([b.t_device_s for b in blocks])   # the vehicle's time_usec: the rig's time
    gyro = np.vstack([b.gyro_dps for b in blocks])
    truth = true_rate_dps(rig.virtual.config, t_device, None)
    assert np.abs(truth).max() > 1.0   # the platter turns
    assert gyro == pytest.approx(truth, abs=1e-4)   # HIGHRES_IMU's float32 rad/s
    imu = read_gyro_run(recorded_and_exported(blocks, tmp_path))
    assert (tmp_path / "rec" / GYRO).stat().st_size > 0
    assert imu.spec.Kg_nominal_per_dps == (1.0, 1.0, 1.0) and imu.spec.B_nominal == (0.0, 0.0, 0.0)
    assert imu.run.samples == len(gyro)
    assert imu.gyro == pytest.approx(gyro, abs=1e-6)
