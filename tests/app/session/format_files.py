"""One file of every kind triadcal reads, each written by the code that writes it, for the tests of the
format table (app/session/formats.py) and of what the window opens."""
from pathlib import Path

import numpy as np

from triadcal.app.recording.recorder import HEADER, META, Recorder
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.dynamic import EstimateTrack, Regime
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.fixture_file import write_fixture
from triadcal.estimator.multi.session import SESSION_FILE, write_session
from triadcal.estimator.multi.stand_result import StandResult
from triadcal.estimator.results import STAND_KEYS
from triadcal.estimator.runfile import sidecar_path, write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.estimator.trajectory_file import save_trajectory
from triadcal.plugins.api import AngleBlock, OutputBlock


def write_one_of_each(folder: Path) -> list[tuple[str, Path]]:
    """(the format's name, a path of it) for every format, and more than one way in where there is:
    a folder and its session.json, a recording and its files, a simulated truth beside a result."""
    rng = np.random.default_rng(5)
    config = with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(6, dwell_s=8.0, move_s=4.0),
                            sample_rate_hz=50.0)
    sim = simulate(config, rng)
    run = folder / "run.csv"
    write_run(run, sim.run)
    result = calibrate_static(sim.run)
    result.save(folder / "static-result.json")
    sim.truth.save(folder / "truth.json")
    CalibrationFile(result, CalibrationRecord.now("SN-7", "op", "stand")).save(folder / "SN-7.cal.json")
    stand = dict.fromkeys(STAND_KEYS, 1.0)
    StandResult(stand, stand, None, ("SN-1", "SN-2"), 12.0, 600, {}).save(folder / "stand.json")
    track = EstimateTrack(("W0_x", "K_x"))
    for k in range(20):
        track.append(0.1 * k, Regime.STILL if k < 10 else Regime.OSCILLATION, [1500.0 + k, 174.0], [1.0 / (k + 1), 0.1])
    track.to_csv(folder / "track.csv")
    session = folder / "session"
    write_session(session, {"SN-1": sim.run, "SN-2": sim.run})
    recording = folder / "recording"
    _small_recording(recording)
    save_trajectory(folder / "plan.json", HarmonicLaw(), name="the seed's law")
    write_fixture(folder / "fixture.json", Fixture.evenly(3, (133.0, 25.0, 36.0)))
    return [
        ("run", run), ("run", session / "SN-1.csv"),
        ("run's sidecar", sidecar_path(run)), ("run's sidecar", session / "SN-2.json"),
        ("result", folder / "static-result.json"), ("result", folder / "truth.json"),
        ("calibration file", folder / "SN-7.cal.json"),
        ("stand result", folder / "stand.json"),
        ("estimate track", folder / "track.csv"),
        ("session folder", session), ("session folder", session / SESSION_FILE),
        ("recording", recording), ("recording", recording / HEADER), ("recording", recording / META),
        ("trajectory file", folder / "plan.json"),
        ("fixture file", folder / "fixture.json"),
    ]


def _small_recording(directory: Path) -> None:
    recorder = Recorder(directory)
    recorder.start(trajectory={"type": "StaticPlan", "duration_s": 1.0})
    recorder.trajectory_started(10.0)
    t = 10.0 + np.arange(101) / 100
    recorder.write_angles(AngleBlock(t, np.column_stack([0.1 * (t - 10), np.zeros_like(t)])))
    recorder.write_outputs(OutputBlock(t[1:], np.column_stack([t[1:], t[1:], t[1:]]) + 1500.0))
    recorder.finish(status="complete", message="run complete")
