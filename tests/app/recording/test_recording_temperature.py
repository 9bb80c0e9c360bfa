"""A module's temperature recorded and exported (issue 26): temperature.f64 beside the outputs,
read back onto the output samples on the module's clock, and the export's temp_C column; a
recording without it exports as before."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.app.acquisition.stream import AcquisitionStream
from triadcal.app.recording.reader import export_run
from triadcal.app.recording.recorder import OUTPUTS, TEMPERATURE, Recorder
from triadcal.estimator.runfile import RunMeta, read_run
from triadcal.plugins.api import AngleBlock, OutputBlock


def record(directory, *, with_temperature: bool) -> np.ndarray:
    """A module 40 ppm slow from 2000 s warming 1 deg C a minute, its samples in two blocks."""
    rec = Recorder(directory, meta=RunMeta())
    rec.start(trajectory={"type": "HarmonicLaw", "duration_s": 50.0})
    rec.trajectory_started(105.0)
    t_stand = 100.0 + np.arange(0.0, 60.0, 0.01)
    rec.write_angles(AngleBlock(t_stand, np.column_stack([0.1 * t_stand, np.zeros_like(t_stand)])))
    t_module = 100.0 + np.arange(0.0, 60.0, 0.005)
    temp = 25.0 + (t_module - 100.0) / 60.0
    for part in np.array_split(np.arange(len(t_module)), 2):
        rec.write_outputs(OutputBlock(t_module[part], np.ones((len(part), 3)), t_device_s=2000.0 + t_module[part]
                                      * (1 - 40e-6), t_received_s=t_module[part],
                                      temp_C=temp[part] if with_temperature else None))
    rec.finish(status="complete", message="done")
    return temp


def test_a_recording_with_temperature_exports_the_column(tmp_path):
    record(tmp_path / "rec", with_temperature=True)
    assert (tmp_path / "rec" / TEMPERATURE).stat().st_size > 0
    run = export_run(tmp_path / "rec", tmp_path / "run.csv")
    back = read_run(tmp_path / "run.csv")
    assert (tmp_path / "run.csv").read_text().splitlines()[0].endswith(",temp_C")
    # run time 0 is the trajectory's start, 5 s into the module's warming
    assert back.temp_C == pytest.approx(25.0 + (5.0 + back.t) / 60.0, abs=1e-3)
    assert run.temp_C is not None and len(back.temp_C) == back.samples


def test_a_recording_without_temperature_exports_as_before(tmp_path):
    record(tmp_path / "rec", with_temperature=False)
    assert not (tmp_path / "rec" / TEMPERATURE).exists() and (tmp_path / "rec" / OUTPUTS).exists()
    export_run(tmp_path / "rec", tmp_path / "run.csv")
    assert read_run(tmp_path / "run.csv").temp_C is None
    assert "temp_C" not in (tmp_path / "run.csv").read_text().splitlines()[0]


def test_the_live_stream_carries_the_temperature_with_its_samples():
    stream = AcquisitionStream(0.0)
    t = np.arange(0.0, 1.0, 0.01)
    stream.feed_angles(AngleBlock(np.arange(-0.1, 1.2, 0.05), np.zeros((26, 2))))
    chunks = stream.feed_outputs(OutputBlock(t, np.ones((len(t), 3)), temp_C=20.0 + t))
    chunks += stream.feed_outputs(OutputBlock(t + 1.0, np.ones((len(t), 3))))  # a block without one
    assert chunks[0].temp_C == pytest.approx(20.0 + chunks[0].t_s)
    assert all(c.temp_C is None for c in chunks[1:])
