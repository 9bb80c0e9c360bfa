"""A recording exported: the run format for a module of one triad, a session folder (one run per
triad, docs/multi_module.md) for a module that samples several."""
from __future__ import annotations

from pathlib import Path

from triadcal.app.acquisition.stamps import StampCounts
from triadcal.estimator.gyro.runfile import GyroRun
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.session import check_session_output, write_session
from triadcal.estimator.runfile import RunData, check_run_output, write_run

from .reader import Recording, recording_to_imu, recording_to_session, write_imu_run
from .recorder import RECORDING_FILES


def check_export(target: Path, recording_dir: Path, fixture: Fixture | None, what: str = "--export") -> None:
    """Before the work: `target` can take the export and is none of the recording's files."""
    inputs = [Path(recording_dir) / name for name in RECORDING_FILES]
    if fixture is None:
        check_run_output(target, inputs=inputs, what=what)
    else:
        check_session_output(target, fixture.serials, inputs=inputs, what=what)


def aligned(recording: Recording) -> GyroRun | dict[str, RunData]:
    """The recording as its export holds it: a run with its gyro (None for an accelerometer module),
    or a session's runs by serial."""
    return recording_to_imu(recording) if recording.fixture is None else recording_to_session(recording)


def aligned_run(data: GyroRun | dict[str, RunData]) -> RunData:
    """The run of aligned(recording), the first triad's of a session."""
    return data.run if isinstance(data, GyroRun) else next(iter(data.values()))


def export_recording(target: Path, recording: Recording, data: GyroRun | dict[str, RunData]) -> str:
    """Writes the export of `data` (aligned(recording)); returns the line that says what was written."""
    fixture = recording.fixture
    if isinstance(data, GyroRun):
        if data.gyro is None:
            write_run(target, data.run)
        else:
            write_imu_run(target, data)
        return f"wrote {target} and {target.with_suffix('.json')}" + ("" if data.gyro is None else
                                                                      " (with the gyro's columns, deg/s)")
    assert fixture is not None
    write_session(target, data)
    return f"wrote the session {target} ({len(fixture)} triads: {', '.join(fixture.serials)})"


def notes(recording: Recording, data: GyroRun | dict[str, RunData]) -> list[str]:
    """The lines for stderr: bytes of the recording's files ignored, readings whose time stamps
    were repaired or dropped (the counts the sidecar keeps)."""
    run = aligned_run(data)
    repaired = run.meta.extra["recording"]["repaired_stamps"]
    lines = [StampCounts(repaired.get(stream, {}), run.meta.dropped_samples.get(stream, {}))
             .describe(f"{recording.directory}: {stream}") for stream in ("angles", "outputs")]
    return [*recording.ignored, *(line for line in lines if line)]
