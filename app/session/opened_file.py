"""A file opened without a stand (Qt-free): whatever app/session/formats.py tells it is.

The window shows each in the view it would have filled live: a run, its sidecar or a recording in
the stream plots, a dynamic track in the estimate plots, a result or a calibration file's result
in the results table. A session folder is calibrated on opening (the dynamic method, as `triadcal
calibrate DIR` does), since it is its modules' results and the stand's errors that the window
shows. A kind the window has no view for (a stand result, a trajectory, a fixture) is said in one
line with what to do with it.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from triadcal.app.recording.reader import recording_to_run
from triadcal.app.session.formats import (
    CALIBRATION,
    RECORDING,
    RESULT,
    RUN,
    SESSION,
    SIDECAR,
    TRACK,
    FileFormat,
    FileKindError,
    get_reader,
    unknown_file,
)
from triadcal.app.session.job_listener import JobListener
from triadcal.app.session.multi_module import CalibratedSession, calibrate_session_folder
from triadcal.estimator.dynamic import EstimateTrack
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData, run_csv_path


@dataclass(frozen=True)
class OpenedFile:
    path: Path
    kind: str  # as the log says it: "run", "calibration file of module SN-1", "session of 3 modules"
    run: RunData | None = None
    result: CalibrationResult | None = None
    track: EstimateTrack | None = None
    session: CalibratedSession | None = None


def _session(path: Path, listener: JobListener | None) -> OpenedFile:
    # Its modules' filters run in processes spawned afresh: this runs in a Qt worker thread.
    calibrated = calibrate_session_folder(SESSION.read(path), start_method="spawn", listener=listener)
    return OpenedFile(calibrated.session.folder, f"session of {len(calibrated.serials)} modules", session=calibrated)


def _recording(path: Path, _: JobListener | None) -> OpenedFile:
    recording = RECORDING.read(path)
    return OpenedFile(recording.directory, RECORDING.name, run=recording_to_run(recording))


def _sidecar(path: Path, _: JobListener | None) -> OpenedFile:
    return OpenedFile(run_csv_path(path), RUN.name, run=SIDECAR.read(path))


def _calibration(path: Path, _: JobListener | None) -> OpenedFile:
    calibration = CALIBRATION.read(path)
    return OpenedFile(path, f"{CALIBRATION.name} of module {calibration.record.serial}", result=calibration.result)


# How the window shows a file of each kind it has a view for.
VIEWS: dict[FileFormat, Callable[[Path, JobListener | None], OpenedFile]] = {
    SESSION: _session,
    RECORDING: _recording,
    RUN: lambda path, _: OpenedFile(path, RUN.name, run=RUN.read(path)),
    SIDECAR: _sidecar,
    TRACK: lambda path, _: OpenedFile(path, TRACK.name, track=TRACK.read(path)),
    RESULT: lambda path, _: OpenedFile(path, RESULT.name, result=RESULT.read(path)),
    CALIBRATION: _calibration,
}


def open_file(path: str | Path, listener: JobListener | None = None) -> OpenedFile:
    """Any file or folder of a kind the window shows; raises FileKindError for one of another kind or
    of none, or the format's own error (an InputError naming the file and the problem). A session's
    calibration reports to the listener, which may abort it."""
    path = Path(path)
    found = get_reader(path)
    if found is None:
        raise unknown_file(path)
    view = VIEWS.get(found)
    if view is None:
        raise FileKindError(f"{path.name} is {found.a_name}, which the window does not show: {found.use_for(path)}")
    return view(path, listener)
