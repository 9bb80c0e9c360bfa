"""A multi-module session folder (METHOD.md section 8) calibrated with the dynamic method, Qt-free.

The one path from a session folder to every module's result and the stand's errors: the
command line (`triadcal calibrate DIR --method dynamic`) and the window (File > Open) both
call `calibrate_session_folder`; the estimator's joint estimate (estimator/multi) does the work.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from triadcal.estimator.dynamic import DynamicOptions
from triadcal.estimator.multi.joint import SessionAborted, SessionResult, calibrate_session
from triadcal.estimator.multi.session import SESSION_FILE, Session, SessionModule, read_session
from triadcal.estimator.multi.stand_result import StandResult
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.requirements import StandRequirements
from triadcal.estimator.results import STAND_KEYS, CalibrationResult
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K
from triadcal.estimator.verdict import Verdict

from .comparison import judge
from .job_listener import JobAborted, JobListener
from .report_units import LABELS, RESULT_ROWS, STAND_ERRORS, TIMING


@dataclass(frozen=True)
class CalibratedSession:
    """A session folder as read and its joint dynamic calibration."""

    session: Session
    result: SessionResult

    @property
    def serials(self) -> tuple[str, ...]:
        return self.session.serials

    def module_result(self, serial: str) -> CalibrationResult:
        return self.result.modules[serial]

    def module(self, serial: str) -> SessionModule:
        return self.session.modules[self.serials.index(serial)]

    def nominal(self, serial: str) -> Nominal:
        """The module's own nominal K and W0 (each sidecar carries its module's)."""
        return self.module(serial).meta.nominal()


def session_folder(path: str | Path) -> Path:
    """The folder whether the folder or its session.json was chosen."""
    path = Path(path)
    return path.parent if path.name == SESSION_FILE else path


def calibrate_session_folder(session: Session | str | Path, *, nonlinearity: bool = False,
                             angle_offset_ms: float = 0.0, processes: int | None = None,
                             start_method: str | None = None, listener: JobListener | None = None) -> CalibratedSession:
    """Every module's filter, one process per module up to the cores, then the stand's errors fused.

    `start_method` is the processes' (multiprocessing): the window asks for "spawn", since
    forking a process that runs Qt threads may copy a lock another thread holds. A listener
    hears of each module done (progress in modules) and may abort: the workers are ended and
    JobAborted raised.
    """
    if not isinstance(session, Session):
        session = read_session(session_folder(session))
    options = DynamicOptions(nonlinearity=nonlinearity, angle_offset_ms=angle_offset_ms)
    processes = processes or min(len(session.modules), os.cpu_count() or 1)
    progress = {}
    if listener is not None:
        listener.on_progress(0, len(session.modules), "modules")

        def on_module(serial: str, done: int, total: int) -> None:
            listener.on_message(f"{serial}: filtered ({done} of {total} modules)")
            listener.on_progress(done, total, "modules")

        progress = {"on_module": on_module, "should_stop": listener.abort_event.is_set}
    try:
        result = calibrate_session(session, options, processes=processes, start_method=start_method, **progress)
    except SessionAborted:
        raise JobAborted() from None
    return CalibratedSession(session, result)


# One row per module shows its own parameters; the stand's errors, shared, have a table of their own.
MODULE_COLUMNS = tuple(name for name in RESULT_ROWS if name not in STAND_ERRORS + TIMING)


def module_verdicts(calibrated: CalibratedSession, requirement: StandRequirements,
                    k: float = DEFAULT_COVERAGE_K) -> dict[str, list[Verdict]]:
    """Each module's verdicts by the single-module rule (app.session.comparison.judge), against its own nominal."""
    return {s: judge(calibrated.module_result(s), calibrated.nominal(s), requirement, k) for s in calibrated.serials}


@dataclass(frozen=True)
class StandRow:
    key: str                                # STAND_KEYS
    label: str
    value: float | None                     # arcmin, fused from every module
    sigma: float | None
    alone: dict[str, tuple[float | None, float | None]]   # serial -> that module's own (value, sigma)


def stand_rows(stand: StandResult) -> list[StandRow]:
    """The shared stand errors, fused, beside each module's estimate of them alone."""
    return [StandRow(key, LABELS[key.removesuffix("_arcmin")], stand.values[key], stand.sigma[key],
                     {s: (a["stand"][key], a["sigma"][key]) for s, a in stand.alone.items()})
            for key in STAND_KEYS]
