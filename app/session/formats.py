"""Every kind of file triadcal reads, in one table: its name, how to tell one by its content, its
reader, and what to do with one.

napari's chain of readers: `get_reader(path)` asks each format in turn whether the path is its own,
by content (a JSON's "format" key, a CSV's header line, the header.json or session.json of a folder),
never by the extension alone, and returns the first that says yes, or None. The window opens what it
returns (app/session/opened_file.py: File > Open, Recent files, a file dropped on it); a command that
takes a file of one kind, or of one of a few, asks `expect(path, RESULT, ...)` first, so that a file of
another kind is named as such ("x.json is a calibration file, not a result: ...") before a reader
reads it. Each format is read and written in its home module (the estimator's file formats,
app/recording); this table only points at them.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from triadcal.app.recording.recorder import FIRST_FORMAT, HEADER, RECORDING_FILES, RECORDING_FORMAT
from triadcal.estimator.calfile import CALIBRATION_KEY, CalibrationFile
from triadcal.estimator.errors import InputError
from triadcal.estimator.jsonfile import read_json
from triadcal.estimator.multi.fixture_file import FIXTURE_FORMAT, read_fixture
from triadcal.estimator.multi.session import SESSION_FILE, SESSION_FORMAT, read_session
from triadcal.estimator.results import RESULT_FORMAT, CalibrationResult
from triadcal.estimator.runfile import CSV_HEADER, RUN_FORMAT, read_run, run_csv_path
from triadcal.estimator.trajectory_file import TRAJECTORY_FORMAT, load_trajectory

LONGEST_HEADER = 1 << 16  # characters of a first line looked at: a track's header with every parameter is ~1 kB


class FileKindError(InputError):
    """A file of another kind than the one asked for, or of none triadcal reads; the message says which."""


class Peek:
    """A path as the formats look at it: each part read once, and only when a format asks for it."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @cached_property
    def first_line(self) -> str:
        """The file's first line ("" for a folder, a missing or an unreadable file)."""
        if not self.path.is_file():
            return ""
        try:
            with open(self.path, encoding="utf-8-sig", errors="replace") as src:  # a BOM is no part of a header
                return src.readline(LONGEST_HEADER).rstrip("\r\n")
        except OSError:
            return ""

    @property
    def looks_like_json(self) -> bool:
        return self.first_line.lstrip().startswith("{")

    @cached_property
    def document(self) -> Any:
        """The file's JSON, or None: a CSV of a gigabyte is never parsed for this."""
        if not self.looks_like_json:
            return None
        try:
            return read_json(self.path, ValueError)
        except ValueError:
            return None

    @property
    def format(self) -> Any:
        """The JSON's "format" key (None when it has none)."""
        return self.document.get("format") if isinstance(self.document, dict) else None

    @cached_property
    def header(self) -> list[str]:
        """The first line's cells, as a CSV's header."""
        return [cell.strip() for cell in self.first_line.split(",")]

    def folder_file(self, name: str) -> Peek:
        """`name` in this folder, or beside this file."""
        return Peek((self.path if self.path.is_dir() else self.path.parent) / name)


@dataclass(frozen=True)
class FileFormat:
    name: str                       # as a sentence names one: "calibration file"
    claims: Callable[[Peek], bool]  # is it one, by its content
    read: Callable[[Path], Any]     # the home module's reader: what a file of it holds
    use: str                        # what to do with one; "{path}" is its name

    @property
    def a_name(self) -> str:
        return f"{'an' if self.name[0] in 'aeiou' else 'a'} {self.name}"

    def owns(self, path: str | Path) -> bool:
        return self.claims(Peek(path))

    def use_for(self, path: str | Path) -> str:
        return self.use.format(path=Path(path).name)


def _is_session(peek: Peek) -> bool:
    file = peek.folder_file(SESSION_FILE) if peek.path.is_dir() else peek
    return file.path.name == SESSION_FILE and file.format == SESSION_FORMAT


def _folder(path: Path) -> Path:
    return path if path.is_dir() else path.parent


def _is_recording(peek: Peek) -> bool:
    """The folder, or any of its files (a recording's meta.json is a run's sidecar in form)."""
    member = peek.path.is_dir() or peek.path.name in RECORDING_FILES
    return member and peek.folder_file(HEADER).format in (RECORDING_FORMAT, FIRST_FORMAT)


def _read_recording(path: Path) -> Any:
    from triadcal.app.recording.reader import read_recording  # the acquisition code it needs, only when read

    return read_recording(_folder(path))


def _is_run(peek: Peek) -> bool:
    return set(CSV_HEADER) <= set(peek.header)


def _is_sidecar(peek: Peek) -> bool:
    return peek.format == RUN_FORMAT and not _is_recording(peek)


def _track_columns() -> tuple[str, ...]:
    # Imported when asked: estimator.dynamic's package imports the filter (scipy, filterpy: a second).
    from triadcal.estimator.dynamic.track import TRACK_COLUMNS

    return TRACK_COLUMNS


def _is_track(peek: Peek) -> bool:
    return not peek.looks_like_json and tuple(peek.header[:2]) == _track_columns()


def _read_track(path: Path) -> Any:
    from triadcal.estimator.dynamic.track import EstimateTrack

    return EstimateTrack.from_csv(path)


def _is_result(peek: Peek) -> bool:
    return peek.format == RESULT_FORMAT and CALIBRATION_KEY not in peek.document


def _is_calibration(peek: Peek) -> bool:
    """A result with the calibration record; its reader names what is wrong with the record."""
    return peek.format == RESULT_FORMAT and CALIBRATION_KEY in peek.document


def _is_stand(peek: Peek) -> bool:
    from triadcal.estimator.multi.stand_result import STAND_FORMAT  # imports the filter, as _track_columns

    return peek.format == STAND_FORMAT


def _read_stand(path: Path) -> Any:
    from triadcal.estimator.multi.stand_result import StandResult

    return StandResult.load(path)


def _format_is(name: str) -> Callable[[Peek], bool]:
    return lambda peek: peek.format == name


SESSION = FileFormat("session folder", _is_session, lambda path: read_session(_folder(path)),
                     "calibrate it with `triadcal calibrate {path} --method dynamic`, or open it in the window")
RECORDING = FileFormat("recording", _is_recording, _read_recording,
                       "export it as a run with `triadcal recording {path} --export RUN.csv`")
RUN = FileFormat("run", _is_run, read_run,
                 "calibrate it with `triadcal calibrate {path} --method dynamic -o RESULT.json` "
                 "(and `--track TRACK.csv` for its estimate track)")
SIDECAR = FileFormat("run's sidecar", _is_sidecar, lambda path: read_run(run_csv_path(path)),
                     "the run is the CSV of the same name beside it: give that")
TRACK = FileFormat("estimate track", _is_track, _read_track,
                   "give it to `triadcal report RUN.csv --results ... --track {path}`, or open it in the window")
RESULT = FileFormat("result", _is_result, CalibrationResult.load,
                    "compare it with `triadcal compare {path}`, or make a calibration file of it with "
                    "`triadcal report RUN.csv --results {path} --serial SN --calibration-file CAL.json`")
CALIBRATION = FileFormat("calibration file", _is_calibration, CalibrationFile.load,
                         "apply it to a run with `triadcal apply {path} RUN.csv -o OUT.csv`")
STAND = FileFormat("stand result", _is_stand, _read_stand,
                   "open the session folder it was fused from in the window to see the stand's errors beside "
                   "the modules' results")
TRAJECTORY = FileFormat("trajectory file", _format_is(TRAJECTORY_FORMAT), load_trajectory,
                        "`triadcal plan --trajectory {path}` shows its bound")
FIXTURE = FileFormat("fixture file", _format_is(FIXTURE_FORMAT), read_fixture,
                     "choose it as the fixture on the wizard's session step, or `triadcal simulate --fixture {path}`")

FORMATS = (SESSION, RECORDING, RUN, SIDECAR, TRACK, RESULT, CALIBRATION, STAND, TRAJECTORY, FIXTURE)


def get_reader(path: str | Path) -> FileFormat | None:
    """The format whose file `path` is, or None."""
    peek = Peek(path)
    return next((fmt for fmt in FORMATS if fmt.claims(peek)), None)


def expect(path: str | Path, *wanted: FileFormat, flag: str = "") -> FileFormat | None:
    """The format of `path` when it is one of `wanted`; None when no format claims it, so that the
    wanted format's reader says what is wrong with it. A file of another kind raises FileKindError."""
    found = get_reader(path)
    if found is None or found in wanted:
        return found
    names = " or ".join(fmt.a_name for fmt in wanted)
    raise FileKindError(f"{flag + ': ' if flag else ''}{Path(path).name} is {found.a_name}, not {names}: "
                        f"{found.use_for(path)}")


def read_as(path: str | Path, wanted: FileFormat, flag: str = "") -> Any:
    """What a file of the wanted format holds, read by its reader; a file of another kind is refused first."""
    expect(path, wanted, flag=flag)
    return wanted.read(Path(path))


def load_result(path: str | Path, flag: str = "") -> CalibrationResult:
    """A result, or the result a calibration file holds (both are in the result format)."""
    expect(path, RESULT, CALIBRATION, flag=flag)
    return CalibrationResult.load(path)


def unknown_file(path: str | Path) -> FileKindError:
    """The error for a path that no format claims, saying what it is instead."""
    peek = Peek(path)
    if not peek.path.exists():
        return FileKindError(f"{peek.path}: no such file")
    if peek.path.is_dir():
        reason = f"a folder with neither a recording's {HEADER} nor a session's {SESSION_FILE}"
    elif isinstance(peek.document, dict) and "format" in peek.document:
        reason = f"its format {peek.format!r} is none of triadcal's"
    elif peek.document is not None:
        reason = "a JSON file without the 'format' key of triadcal's files"
    elif peek.looks_like_json:
        reason = "not valid JSON"
    else:
        reason = (f"neither a run (a CSV whose header has {','.join(CSV_HEADER)}) nor an estimate track "
                  f"(a CSV whose header starts {','.join(_track_columns())})")
    return FileKindError(f"{peek.path.name}: not a file triadcal reads: {reason}")
