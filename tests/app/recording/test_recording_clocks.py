"""A recording keeps each device's raw stamps; the run is put on the module's clock through
clock maps fitted over the whole recording. Recordings of format 1 (no raw stamps) still read."""
from __future__ import annotations

import json

import numpy as np
import pytest

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import ANGLES, HEADER, OUTPUTS, Recorder
from triadcal.estimator.runfile import RunMeta
from triadcal.plugins.api import AngleBlock, OutputBlock

LATENCY_S, JITTER_S = 5e-3, 2e-3
OMEGA = 2 * np.pi * 0.2  # the angle's law: 0.5 rad sin(OMEGA t), t true time


def arrivals(t_true, rng):
    return np.maximum.accumulate(t_true + LATENCY_S + rng.exponential(JITTER_S, len(t_true)))


def record_two_clocks(directory, seconds=60.0):
    """A stand 80 ppm fast from 500 s and a module 40 ppm slow from 2000 s, each on a link with
    5 ms latency and jitter; the live host times are the receive times (the worst live map)."""
    rng = np.random.default_rng(7)
    rec = Recorder(directory, meta=RunMeta())
    rec.start(trajectory={"type": "HarmonicLaw", "duration_s": seconds - 10.0})
    rec.trajectory_started(105.0)
    t_stand = 100.0 + np.arange(0.0, seconds, 0.01)
    stand_rx = arrivals(t_stand, rng)
    rec.write_angles(AngleBlock(stand_rx, np.column_stack([0.5 * np.sin(OMEGA * t_stand), np.zeros_like(t_stand)]),
                                t_device_s=500.0 + t_stand * (1 + 80e-6), t_received_s=stand_rx))
    t_module = 100.0 + np.arange(0.0, seconds, 0.005)
    module_rx = arrivals(t_module, rng)
    rec.write_outputs(OutputBlock(module_rx, np.column_stack([t_module] * 3),
                                  t_device_s=2000.0 + t_module * (1 - 40e-6), t_received_s=module_rx))
    rec.finish(status="complete", message="done")
    return t_module


def test_the_run_is_on_the_modules_clock_with_the_angles_where_they_were(tmp_path):
    t_module = record_two_clocks(tmp_path / "rec")
    recording = read_recording(tmp_path / "rec")
    assert recording.angles.shape[1] == 6 and recording.outputs.shape[1] == 7
    run = recording_to_run(recording)
    t_true = run.outputs[:, 0]  # each output row holds its sample's true time
    module_clock = 2000.0 + t_true * (1 - 40e-6)
    np.testing.assert_allclose(np.diff(run.t), np.diff(module_clock), atol=1e-9)  # the module's own stamps
    # t0 is a host time, on the module's clock where the module's readings arrived fastest then
    assert run.t[0] == pytest.approx(module_clock[0] - (2000.0 + (105.0 - LATENCY_S) * (1 - 40e-6)), abs=1e-4)
    # Both links are equally fast: the angles at a row are the stand's at its sample's true time.
    error_s = (run.angles_rad[:, 0] - 0.5 * np.sin(OMEGA * t_true)) / (0.5 * OMEGA)
    assert np.abs(error_s).max() < 1e-4  # 0.1 ms at the law's fastest (the interpolation's error below it)
    assert len(t_module) > run.samples > 0.8 * len(t_module)


def test_a_recording_of_format_1_is_read_as_on_the_hosts_time_base(tmp_path):
    directory = tmp_path / "old"
    rec = Recorder(directory, meta=RunMeta())
    rec.start(trajectory={"type": "HarmonicLaw", "duration_s": 0.9})
    rec.trajectory_started(10.0)
    t = 10.0 + np.arange(101) / 100
    rec.write_angles(AngleBlock(t, np.column_stack([0.1 * (t - 10), np.zeros_like(t)])))
    rec.write_outputs(OutputBlock(t[1:], np.column_stack([t[1:]] * 3)))
    rec.finish(status="complete", message="done")
    for name, width in ((ANGLES, 4), (OUTPUTS, 5)):  # drop the raw stamps, as format 1 wrote
        rows = np.frombuffer((directory / name).read_bytes(), "<f8").reshape(-1, width + 2)
        (directory / name).write_bytes(np.ascontiguousarray(rows[:, :width]).tobytes())
    header = json.loads((directory / HEADER).read_text())
    (directory / HEADER).write_text(json.dumps({**header, "format": "triadcal-recording/1"}))
    recording = read_recording(directory)
    np.testing.assert_array_equal(recording.angles[:, -2], recording.angles[:, 0])
    run = recording_to_run(recording)
    np.testing.assert_allclose(run.t, np.arange(1, 91) / 100, atol=1e-9)
    np.testing.assert_allclose(run.angles_rad[:, 0], 0.1 * run.t, atol=1e-9)
