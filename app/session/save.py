"""Save one module's session (Qt-free; the engine runs it): its results, calibration file, report,
recordings and estimate track, and its history entry."""
from __future__ import annotations

import shutil
from pathlib import Path

from triadcal.app.history.offline import save_calibration
from triadcal.estimator.atomic import copy_file
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.multi.fixture import serial_file_stem
from triadcal.estimator.runfile import sidecar_path, write_run

from .settings import safe_file_name


def module_stem(serial: str) -> str:
    """The stem of one module's saved files: its serial made a file-name part, refused where none can be
    made of it (too long, '..'): said before the session's work, never after it."""
    return serial_file_stem(safe_file_name(serial) or "module")


def save_session(folder: Path, serial: str, operator: str, stand: str, chosen: str, session, settings,
                 what: dict[str, bool], listener, history_db: str | None = None) -> list[Path]:
    """Write what was asked for and store the calibration in the history (`history_db`: a path
    or URL, None for the default); returns the paths written."""
    stem = module_stem(serial)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    measured = {m: r for m, r in session.results.items() if m != "truth"}
    if what.get("recording"):
        for method, directory in session.recordings.items():  # the raw streams as recorded
            target = folder / f"{stem}-{method}-recording"
            shutil.copytree(directory, target, dirs_exist_ok=True, copy_function=copy_file)
            written.append(target)
        for method, run in session.runs.items():
            path = folder / f"{stem}-{method}-run.csv"
            write_run(path, run)
            written += [path, sidecar_path(path)]
        for method, track in session.tracks.items():
            path = folder / f"{stem}-{method}-track.csv"
            track.to_csv(path)
            written.append(path)
    for method, result in session.results.items():
        path = folder / f"{stem}-{safe_file_name(method)}-result.json"
        result.save(path)
        written.append(path)
    calibration = report = None
    run_name = f"{stem}-{chosen}-run.csv" if what.get("recording") else None
    if what.get("calibration"):
        chosen_run = session.runs.get(chosen)
        record = CalibrationRecord.now(serial, operator, stand, run_file=run_name,
                                       temperature_C=chosen_run.mean_temp_C if chosen_run is not None else None)
        calibration = CalibrationFile(measured[chosen], record)
        written.append(calibration.save(folder / f"{stem}.cal.json"))
    if what.get("report"):
        from triadcal.app.report.build import build_report

        run = session.runs.get("dynamic") or session.runs.get("static")
        info = {"serial": serial, "operator": operator, "stand": stand, "run_file": run_name,
                "track": session.tracks.get("dynamic"), "coverage_k": settings.coverage_k}
        report = build_report(run, list(session.results.values()), folder / f"{stem}-report.pdf",
                              session=info, requirement=settings.requirement())
        written.append(report)
    for path in written:
        listener.on_message(f"saved {path}")
    if calibration is not None and what.get("history"):
        save_calibration(calibration, history_db, report_file=str(report) if report else None,
                         run_file=folder / run_name if run_name else None, say=listener.on_message)
    return written
