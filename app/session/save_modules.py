"""Save a multi-module session (Qt-free; the window runs it in a worker): per module its result
and calibration file and, if asked, its history entry; the stand's errors (stand.json); one
report for the session. Every path is checked before anything is written, and none may be an input."""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from triadcal.estimator.atomic import check_writable
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.requirements import StandRequirements

from .job_listener import JobListener
from .multi_module import CalibratedSession

STAND_FILE = "stand.json"
REPORT_FILE = "session-report.pdf"


def save_modules(folder: Path, calibrated: CalibratedSession, operator: str, stand: str,
                 requirement: StandRequirements, k: float, what: Mapping[str, bool], listener: JobListener,
                 history_db: str | None = None) -> list[Path]:
    """Write what was asked for and store each module's calibration in the history (`history_db`:
    a path or URL, None for the default); returns the paths written."""
    folder.mkdir(parents=True, exist_ok=True)
    results = {s: folder / f"{s}-dynamic-result.json" for s in calibrated.serials}
    calibrations = {s: folder / f"{s}.cal.json" for s in calibrated.serials} if what.get("calibration") else {}
    report = folder / REPORT_FILE if what.get("report") else None
    planned = [*results.values(), *calibrations.values(), folder / STAND_FILE, *([report] if report else [])]
    for path in planned:
        check_writable(path, inputs=calibrated.session.inputs, what="save")
    for serial, path in results.items():
        calibrated.module_result(serial).save(path)
    calibrated.result.stand.save(folder / STAND_FILE)
    files = {}
    for serial, path in calibrations.items():
        record = CalibrationRecord.now(serial, operator, stand, run_file=calibrated.module(serial).csv_path.name)
        files[serial] = CalibrationFile(calibrated.module_result(serial), record)
        files[serial].save(path)
    if report is not None:
        from triadcal.app.report.session_report import build_session_report

        build_session_report(calibrated, report, requirement, k, operator=operator, stand=stand)
    for path in planned:
        listener.on_message(f"saved {path}")
    if what.get("history"):
        from triadcal.app.history.offline import save_calibration

        if not files:
            listener.on_message("history: nothing stored, the calibration files were not asked for")
        for serial, calibration in files.items():
            save_calibration(calibration, history_db, report_file=str(report) if report else None,
                             run_file=calibrated.module(serial).csv_path, say=listener.on_message)
    return planned
