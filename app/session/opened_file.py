"""A file opened without a stand (Qt-free): a run, a recording, a result, an estimate track
or a multi-module session folder.

The window shows each in the view it would have filled live: a run or a recording in the
stream plots, a dynamic track in the estimate plots, a result in the results table. A
session folder is calibrated on opening (the dynamic method, as `triadcal calibrate DIR`
does), since it is its modules' results and the stand's errors that the window shows.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.app.recording.recorder import HEADER
from triadcal.app.session.job_listener import JobListener
from triadcal.app.session.multi_module import CalibratedSession, calibrate_session_folder, is_session_folder
from triadcal.estimator.dynamic import EstimateTrack
from triadcal.estimator.errors import InputError
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData, read_run

TRACK_HEADER = "t_s,regime"  # the first cells of EstimateTrack.to_csv's header


class OpenFileError(InputError):
    """A file that is none of the kinds the window opens; the message says which it takes."""


@dataclass(frozen=True)
class OpenedFile:
    path: Path
    run: RunData | None = None
    result: CalibrationResult | None = None
    track: EstimateTrack | None = None
    session: CalibratedSession | None = None

    @property
    def kind(self) -> str:
        if self.session is not None:
            return f"session of {len(self.session.serials)} modules"
        return "run" if self.run is not None else "result" if self.result is not None else "estimate track"


def open_file(path, listener: JobListener | None = None) -> OpenedFile:
    """A session folder (or its session.json), a recording folder (or its header file), a result
    JSON, a track CSV or a run CSV; raises OpenFileError, or the reader's own error (a ValueError
    naming the file and the problem). A session's calibration reports to the listener, which may
    abort it."""
    path = Path(path)
    if is_session_folder(path):
        # Its modules' filters run in processes spawned afresh: this runs in a Qt worker thread.
        calibrated = calibrate_session_folder(path, start_method="spawn", listener=listener)
        return OpenedFile(calibrated.session.folder, session=calibrated)
    if path.name == HEADER:
        path = path.parent
    if path.is_dir():
        return OpenedFile(path, run=recording_to_run(read_recording(path)))
    if not path.exists():
        raise OpenFileError(f"{path}: no such file")
    if path.suffix == ".json":
        return OpenedFile(path, result=CalibrationResult.load(path))
    if path.suffix == ".csv":
        with open(path, encoding="utf-8", errors="replace") as src:
            first = src.readline()
        if first.startswith(TRACK_HEADER):
            return OpenedFile(path, track=EstimateTrack.from_csv(path))
        return OpenedFile(path, run=read_run(path))
    raise OpenFileError(f"{path.name}: not a run (.csv with its .json sidecar), a result (.json), an estimate "
                        f"track (.csv), a recording or a session (folder)")
