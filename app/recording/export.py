"""A recording exported: the run format for a module of one triad, a session folder (one run per
triad, docs/multi_module.md) for a module that samples several."""
from __future__ import annotations

from pathlib import Path

from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.session import check_session_output, write_session
from triadcal.estimator.runfile import check_run_output, write_run

from .reader import Recording, recording_to_run, recording_to_session
from .recorder import RECORDING_FILES


def check_export(target: Path, recording_dir: Path, fixture: Fixture | None, what: str = "--export") -> None:
    """Before the work: `target` can take the export and is none of the recording's files."""
    inputs = [Path(recording_dir) / name for name in RECORDING_FILES]
    if fixture is None:
        check_run_output(target, inputs=inputs, what=what)
    else:
        check_session_output(target, fixture.serials, inputs=inputs, what=what)


def export_recording(target: Path, recording: Recording) -> str:
    """Writes the export; returns the line that says what was written."""
    fixture = recording.fixture
    if fixture is None:
        write_run(target, recording_to_run(recording))
        return f"wrote {target} and {target.with_suffix('.json')}"
    write_session(target, recording_to_session(recording))
    return f"wrote the session {target} ({len(fixture)} triads: {', '.join(fixture.serials)})"
