"""Recording: killed mid-run and read back; torn rows; fsync cadence; export to the run format."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import triadcal.app.recording.recorder as recorder_module
from triadcal.app.recording.reader import RecordingError, export_run, read_recording, recording_to_run
from triadcal.app.recording.recorder import ANGLES, OUTPUTS, Recorder
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.runfile import RunMeta, read_run
from triadcal.estimator.simulate import preset
from triadcal.estimator.static import calibrate_static
from triadcal.plugins.api import AngleBlock, DeviceInfo, OutputBlock

CHILD = Path(__file__).with_name("sim_recording_child.py")
ROOT = Path(__file__).resolve().parents[3]
HOLD_AT_S = 183.0  # 7 s into the last of 12 dwells (the plan lasts 186 s)


def test_sigkill_mid_run_loses_at_most_the_last_second_and_still_calibrates(tmp_path):
    out = tmp_path / "rec"
    child = subprocess.Popen([sys.executable, str(CHILD), str(out), "--hold-at", str(HOLD_AT_S)], cwd=ROOT,
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env={**os.environ, "PYTHONPATH": str(ROOT)})
    watchdog = threading.Timer(120.0, child.kill)  # a hung child fails the test instead of hanging it
    watchdog.start()
    try:
        reported = 0.0
        for line in child.stdout:
            if line.strip() == "holding":
                break
            reported = float(line)
        else:
            pytest.fail(f"the child ended before the kill: {child.stderr.read()}")
        child.send_signal(signal.SIGKILL)
        assert child.wait(timeout=30) == -signal.SIGKILL
    finally:
        watchdog.cancel()
        child.kill()
        child.communicate()

    recording = read_recording(out)
    assert not recording.complete and recording.status == "interrupted" and recording.footer is None
    run = recording_to_run(recording)
    assert run.t[-1] >= HOLD_AT_S - 1.0 and run.t[-1] >= reported  # all but at most the last second
    assert run.meta.level_check is not None
    assert run.meta.extra["recording"]["settings"]["preset"] == "static-12"
    assert run.meta.extra["recording"]["plugins"] == {"sim": run.meta.extra["recording"]["plugins"]["sim"]}
    result = calibrate_static(run, nonlinearity=False)
    truth = preset("static-12", np.random.default_rng(7)).truth.as_result().values.flat()
    for name in ("K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z", "alpha_x", "beta_z", "gamma_y"):
        assert abs(result.values.flat()[name] - truth[name]) < 5 * result.sigma.flat()[name], name


def small_recording(directory, **kwargs) -> Recorder:
    rec = Recorder(directory, meta=RunMeta(R_nominal_mm=(130.0, 20.0, 30.0)), settings={"rate": 100},
                   plugins={"sim": "9.9"}, **kwargs)
    rec.start(devices={"stand": DeviceInfo("stand", "sim")}, trajectory={"type": "StaticPlan", "duration_s": 1.0},
              level=LevelCheck(1.25, 0.5))
    rec.trajectory_started(10.0)
    t = 10.0 + np.arange(101) / 100
    rec.write_angles(AngleBlock(t, np.column_stack([0.1 * (t - 10), np.zeros_like(t)]), lost=2))
    rec.write_outputs(OutputBlock(t[1:], np.column_stack([t[1:], t[1:], t[1:]]), lost=1))
    return rec


def test_export_to_the_run_format_with_settings_versions_and_level(tmp_path):
    small_recording(tmp_path / "rec").finish(status="complete", message="run complete")
    run = export_run(tmp_path / "rec", tmp_path / "run.csv")
    back = read_run(tmp_path / "run.csv")
    np.testing.assert_allclose(back.t, np.arange(1, 101) / 100, atol=1e-6)
    np.testing.assert_allclose(back.angles_rad[:, 0], 0.1 * back.t, atol=1e-8)
    assert back.meta.level_check == LevelCheck(1.25, 0.5) and back.meta.R_nominal_mm == (130.0, 20.0, 30.0)
    info = back.meta.extra["recording"]
    assert info["complete"] and info["plugins"] == {"sim": "9.9"} and info["settings"] == {"rate": 100}
    assert (info["lost_angles"], info["lost_outputs"]) == (2, 1) and run.samples == 100


def test_a_torn_last_row_is_dropped(tmp_path):
    small_recording(tmp_path / "rec")  # never finished: the process 'died'
    for name in (ANGLES, OUTPUTS):
        path = tmp_path / "rec" / name
        path.write_bytes(path.read_bytes()[:-5])
    recording = read_recording(tmp_path / "rec")
    assert len(recording.angles) == 100 and len(recording.outputs) == 99 and not recording.complete
    assert "died" in recording.message


def test_files_are_synced_at_least_every_flush_interval(tmp_path, monkeypatch):
    synced = []
    monkeypatch.setattr(recorder_module.os, "fsync", lambda fd: synced.append(wall[0]))
    wall = [0.0]
    rec = Recorder(tmp_path / "rec", wall_clock=lambda: wall[0], flush_interval_s=1.0)
    rec.start()
    block = OutputBlock(np.array([1.0]), np.zeros((1, 3)))
    for step in range(40):
        wall[0] = step * 0.25
        rec.write_outputs(block)
    sync_times = sorted(set(synced))
    assert max(np.diff(sync_times)) <= 1.0 and len(sync_times) >= 9


def test_not_a_recording_is_a_clear_error(tmp_path):
    with pytest.raises(RecordingError, match="header.json: missing; not a recording directory"):
        read_recording(tmp_path)
    rec = Recorder(tmp_path / "empty")
    rec.start()
    rec.finish(status="fault", message="stand: limit")
    with pytest.raises(RecordingError, match=r"no samples recorded \(stand: limit\)"):
        recording_to_run(read_recording(tmp_path / "empty"))


def test_cli_shows_and_exports_an_interrupted_recording(tmp_path, capsys):
    from triadcal.app.cli import main

    small_recording(tmp_path / "rec")  # no footer: cut short
    assert main(["recording", str(tmp_path / "rec"), "--export", str(tmp_path / "out.csv")]) == 0
    out = capsys.readouterr().out
    assert "interrupted" in out and "100 samples" in out and "1 samples" in out and "(marked incomplete)" in out
    assert read_run(tmp_path / "out.csv").meta.extra["recording"]["complete"] is False
    assert main(["recording", str(tmp_path / "nowhere")]) == 2
    assert "header.json: missing" in capsys.readouterr().err
