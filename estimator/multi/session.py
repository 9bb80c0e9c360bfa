"""The session format (METHOD.md section 8): several modules on one stand in one run.

A folder of runs, one per module (`<serial>.csv` and its sidecar, each valid on its own,
each with that module's lever arm and nominal values), all with the same `t_s` and angle
columns, plus `session.json`:

    {"format": "accel-triad-session/1", "modules": ["SN-1.csv", "SN-2.csv", ...]}

The level reading is the stand's, so every sidecar holds the same one (or none). Every
defect raises SessionFileError (a RunFileError) with one line naming the file and what is wrong.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from ..atomic import Named, check_outputs
from ..jsonfile import read_json, write_json
from ..model import LevelCheck
from ..runfile import RunData, RunFileError, RunMeta, read_meta, run_outputs, sidecar_path, write_run
from .fixture import SerialNameError, serial_file_stem

SESSION_FORMAT = "accel-triad-session/1"
SESSION_FILE = "session.json"
MAX_MODULES = 64   # a platter's worth, and a bound on what one typo can ask for


class SessionFileError(RunFileError):
    """A session folder that cannot be read; the message names the file and the defect."""


@dataclass(frozen=True)
class SessionModule:
    serial: str          # the run's file stem
    csv_path: Path
    meta: RunMeta


@dataclass(frozen=True)
class Session:
    folder: Path
    modules: tuple[SessionModule, ...]

    @property
    def serials(self) -> tuple[str, ...]:
        return tuple(m.serial for m in self.modules)

    @property
    def level_check(self) -> LevelCheck | None:
        return self.modules[0].meta.level_check

    @property
    def inputs(self) -> list[Path]:
        """Every file the session is read from (no output may land on one)."""
        files = [self.folder / SESSION_FILE]
        for m in self.modules:
            files += [m.csv_path, sidecar_path(m.csv_path)]
        return files


def read_session(folder: str | Path) -> Session:
    folder = Path(folder)
    doc = read_json(folder / SESSION_FILE, SessionFileError,
                    missing=f"no {SESSION_FILE}: a session folder lists its modules' runs there")
    name = f"{folder.name}/{SESSION_FILE}"
    if not isinstance(doc, dict):
        raise SessionFileError(f"{name}: must be a JSON object")
    if doc.get("format") != SESSION_FORMAT:
        raise SessionFileError(f"{name}: key 'format' is {doc.get('format')!r}, expected {SESSION_FORMAT!r}")
    files = doc.get("modules")
    if not isinstance(files, list) or not files or not all(isinstance(f, str) for f in files):
        raise SessionFileError(f"{name}: key 'modules' must be a non-empty list of run file names")
    modules = []
    for file in files:
        path = folder / file
        if Path(file).name != file or path.suffix.lower() != ".csv":
            raise SessionFileError(f"{name}: module {file!r} must be a .csv file name in the session folder")
        try:
            serial_file_stem(path.stem)
        except SerialNameError as exc:
            raise SessionFileError(f"{name}: module {file!r}: {exc}") from None
        if not path.is_file():
            raise SessionFileError(f"{name}: module {file!r}: no such file in {folder}")
        modules.append(SessionModule(path.stem, path, read_meta(sidecar_path(path))))
    serials = [m.serial for m in modules]
    twice = sorted({s for s in serials if serials.count(s) > 1})
    if twice:
        raise SessionFileError(f"{name}: module {twice[0]!r} is listed twice")
    level = modules[0].meta.level_check
    for m in modules[1:]:
        if m.meta.level_check != level:
            raise SessionFileError(f"{m.csv_path.name}: its level_check differs from {modules[0].csv_path.name}'s: "
                                   "the level reading is the stand's, the same in every sidecar")
    return Session(folder, tuple(modules))


def session_outputs(folder: str | Path, serials: Iterable[str], what: str = "") -> list[Named]:
    """The files a session written in `folder` makes: every run and session.json (for check_outputs)."""
    folder = Path(folder)
    files = [named for serial in serials for named in run_outputs(folder / f"{serial_file_stem(serial)}.csv", what)]
    return [*files, (what, folder / SESSION_FILE)]


def check_session_output(folder: str | Path, serials: Iterable[str], *, inputs: Iterable[str | Path] = (),
                         what: str = "") -> Path:
    """Check, before any work, that a session (every run and session.json) can be written in `folder`."""
    check_outputs(session_outputs(folder, serials, what), [("", source) for source in inputs],
                  folders=[(what, folder)])
    return Path(folder)


def write_session(folder: str | Path, runs: Mapping[str, RunData]) -> Path:
    """Each module's run as `<serial>.csv` and its sidecar, then session.json listing them."""
    folder = Path(folder)
    levels = {repr(run.meta.level_check) for run in runs.values()}
    if len(levels) > 1:
        raise ValueError("the modules' runs must carry the same level reading (the stand's)")
    files = {serial: f"{serial_file_stem(serial)}.csv" for serial in runs}
    for serial, run in runs.items():
        write_run(folder / files[serial], run)
    return write_json(folder / SESSION_FILE, {"format": SESSION_FORMAT, "modules": list(files.values())})
