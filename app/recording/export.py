"""A recording exported: the run format for a module of one triad, a session folder (one run per
triad, docs/multi_module.md) for a module that samples several."""
from __future__ import annotations

from pathlib import Path

from triadcal.app.acquisition.stamps import StampCounts
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.session import check_session_output, write_session
from triadcal.estimator.runfile import RunData, check_run_output, write_run

from .reader import Recording, recording_to_imu, recording_to_run, recording_to_session, write_imu_run
from .recorder import RECORDING_FILES


def check_export(target: Path, recording_dir: Path, fixture: Fixture | None, what: str = "--export") -> None:
    """Before the work: `target` can take the export and is none of the recording's files."""
    inputs = [Path(recording_dir) / name for name in RECORDING_FILES]
    if fixture is None:
        check_run_output(target, inputs=inputs, what=what)
    else:
        check_session_output(target, fixture.serials, inputs=inputs, what=what)


def aligned(recording: Recording) -> RunData | dict[str, RunData]:
    """The recording as its export holds it: a run, or a session's runs by serial."""
    return recording_to_run(recording) if recording.fixture is None else recording_to_session(recording)


def export_recording(target: Path, recording: Recording, data: RunData | dict[str, RunData]) -> str:
    """Writes the export of `data` (aligned(recording)); returns the line that says what was written."""
    fixture = recording.fixture
    if isinstance(data, RunData):
        if recording.gyro is None:
            write_run(target, data)
        else:   # aligned again with its gyro: the export's run and the gyro's rows are the same samples
            write_imu_run(target, recording_to_imu(recording))
        return f"wrote {target} and {target.with_suffix('.json')}" + ("" if recording.gyro is None else
                                                                      " (with the gyro's columns, deg/s)")
    assert fixture is not None
    write_session(target, data)
    return f"wrote the session {target} ({len(fixture)} triads: {', '.join(fixture.serials)})"


def notes(recording: Recording, data: RunData | dict[str, RunData]) -> list[str]:
    """The lines for stderr: bytes of the recording's files ignored, readings whose time stamps
    were repaired or dropped (the counts the sidecar keeps)."""
    run = data if isinstance(data, RunData) else next(iter(data.values()))
    repaired = run.meta.extra["recording"]["repaired_stamps"]
    lines = [StampCounts(repaired.get(stream, {}), run.meta.dropped_samples.get(stream, {}))
             .describe(f"{recording.directory}: {stream}") for stream in ("angles", "outputs")]
    return [*recording.ignored, *(line for line in lines if line)]
