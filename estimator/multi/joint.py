"""The dynamic method on a session: every module's own filter, then the stand's errors fused.

Each module's run goes through the single-module filter unchanged (live pass and
refinement, as calibrate_dynamic does), in parallel processes; the modules' estimates
and covariances are then fused (fusion.py): the stand's errors once, from every module's
data, and each module's own parameters conditioned on them. `SessionCalibrator` does the
same live, on the modules' closed-loop filters, for a display during the run.
"""
from __future__ import annotations

import hashlib
import multiprocessing
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..checked_blocks import CheckedBlocks
from ..dwell import CalibrationInputError
from ..dynamic import DynamicCalibrator, DynamicOptions
from ..dynamic.calibrator import DYNAMIC_BUDGET_NOTE, Samples, TimingError
from ..dynamic.layout import LEVEL_DEPENDENT, parameter_names, parameter_set, prior_sigma, report_offset, report_scale
from ..dynamic.track import LatestStep
from ..model import ARCMIN, LevelCheck
from ..results import CalibrationResult
from ..runfile import RunMeta
from ..uncertainty import UncertaintyBudget
from .fusion import STAND, JointEstimate, ModuleEstimate, StandKnowledge, fuse
from .session import Session
from .stand_result import StandResult

SESSION_NOTE = ("session of {n} modules: the stand's errors fused from every module's filter by information, "
                "this module's parameters conditioned on them (docs/multi_module.md)")


@dataclass(frozen=True)
class ModulePass:
    """One module's run through the single-module filter: its own result and its Gaussian estimate."""

    serial: str
    result: CalibrationResult     # the module alone
    estimate: ModuleEstimate      # internal units (layout.parameter_names)
    columns: str                  # digest of the t_s and angle columns, to check they are the session's
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class SessionResult:
    modules: dict[str, CalibrationResult]
    stand: StandResult
    alone: dict[str, CalibrationResult]   # each module's own result, before the fusion
    warnings: dict[str, tuple[str, ...]]  # each run's plausibility warnings


def filter_estimate(calibrator: DynamicCalibrator) -> ModuleEstimate:
    """The filter's parameter estimate and covariance."""
    f = calibrator.filter
    prior_centre = np.zeros(len(f.p)) if f.closed_loop else f.p.copy()
    return ModuleEstimate(f.estimate.copy(), f.covariance, prior_centre)


def module_pass(serial: str, csv_path: Path, options: DynamicOptions) -> ModulePass:
    """The module's run file read block by block (each block checked for plausibility) through its filter."""
    blocks = CheckedBlocks(csv_path)
    try:
        return module_pass_blocks(serial, blocks.meta, blocks, options, blocks.warnings)  # filled by the first pass
    except (CalibrationInputError, TimingError) as exc:
        raise CalibrationInputError(f"{csv_path.name}: {exc}") from None


# Filter steps per second of the live pass that only gives the refinement its linearisation
# point: the refinement is one Gauss-Newton step, so its result moves with the reference to
# second order only (measured on 3 seeds of table4-exp1, against a reference from steps at
# 100 Hz: 0.003 sigma at most from one at 20 Hz, 0.005 sigma from one at 10 Hz), and the pass
# costs about a ninth.
REFERENCE_STEP_HZ = 10.0


def module_pass_blocks(serial: str, meta: RunMeta, blocks: Callable[[], Iterable[Samples]], options: DynamicOptions,
                       warnings: Sequence[str] = ()) -> ModulePass:
    """Live pass and refinement (calibrate_dynamic's two passes) over `blocks()`, called once a pass;
    with options.refine, the live pass steps at REFERENCE_STEP_HZ at most."""
    digest = hashlib.sha256()
    live_hz = min(options.step_hz, REFERENCE_STEP_HZ) if options.refine else options.step_hz
    names = parameter_names(options.nonlinearity)
    live = DynamicCalibrator(meta, replace(options, refine=False, step_hz=live_hz), track=LatestStep(names))
    for t, angles, outputs in blocks():
        digest.update(t.tobytes())
        digest.update(angles.tobytes())
        live.update(t, angles, outputs)
    final = live
    if options.refine:
        final = DynamicCalibrator(meta, options, reference=live.filter.estimate, track=LatestStep(names))
        for samples in blocks():
            final.update(*samples)
    result = final.live_result()
    if options.refine:
        alone = live.live_result()
        result = replace(result, extra=dict(result.extra, live={"values": alone.flat(), "sigma": alone.flat_sigma(),
                                                                "step_hz": live_hz}))
    return ModulePass(serial, result, filter_estimate(final), digest.hexdigest(), tuple(warnings))


def stand_knowledge(level: LevelCheck | None, options: DynamicOptions) -> StandKnowledge:
    """The stand prior every module's filter started from and the session's level reading, internal units."""
    prior = prior_sigma(options.nonlinearity)[STAND] * options.prior_scale
    if level is None:
        return StandKnowledge(prior)
    return StandKnowledge(prior, (level.delta_psi_minus_delta_lambda2_arcmin * ARCMIN, level.sigma_arcmin * ARCMIN))


def _report(meta: RunMeta, options: DynamicOptions, m: ModuleEstimate) -> tuple[dict[str, float | None], ...]:
    """Values and sigmas in report units by name; None where the motion alone cannot separate them."""
    names = parameter_names(options.nonlinearity)
    nominal = meta.nominal()
    scale, offset = report_scale(nominal, names), report_offset(nominal, names)
    values = offset + scale * m.estimate
    sigma = scale * np.sqrt(np.clip(np.diag(m.covariance), 0.0, None))
    hidden = set(LEVEL_DEPENDENT) if meta.level_check is None else set()
    return tuple({n: (None if n in hidden else float(x)) for n, x in zip(names, row)} for row in (values, sigma))


def session_module_result(alone: CalibrationResult, meta: RunMeta, options: DynamicOptions,
                          fused: ModuleEstimate, joint: JointEstimate, modules: int) -> CalibrationResult:
    """The module's result with the session's estimate: the fused stand, its parameters conditioned on it."""
    values, sigma = _report(meta, options, fused)
    sigma_set = parameter_set(sigma)
    extra = dict(alone.extra, stand_covariance_arcmin2=(joint.stand_covariance / ARCMIN**2).tolist(),
                 session={"modules": modules, "alone": {"values": alone.flat(), "sigma": alone.flat_sigma()}})
    return replace(alone, values=parameter_set(values), sigma=sigma_set, notes=alone.notes + (
        SESSION_NOTE.format(n=modules),), extra=extra,
        uncertainty_budget=UncertaintyBudget.type_a_only(sigma_set.flat(), DYNAMIC_BUDGET_NOTE))


def combine(metas: Sequence[RunMeta], passes: Sequence[ModulePass], options: DynamicOptions) -> SessionResult:
    """The session's result from its modules' passes and their runs' metadata (in the same order)."""
    first = passes[0]
    for p in passes[1:]:
        if p.columns != first.columns:
            raise CalibrationInputError(f"{p.serial}: its t_s or angle columns differ from {first.serial}'s: "
                                        "a session's runs share one time base and the stand's readings")
    level = metas[0].level_check
    joint = fuse([p.estimate for p in passes], stand_knowledge(level, options))
    modules = {}
    for p, meta, fused in zip(passes, metas, joint.modules):
        modules[p.serial] = session_module_result(p.result, meta, options, fused, joint, len(passes))
    stand = StandResult.from_joint(joint, level is not None, tuple(p.serial for p in passes),
                                   {p.serial: p.result for p in passes}, first.result.duration_s,
                                   first.result.samples)
    return SessionResult(modules, stand, {p.serial: p.result for p in passes}, {p.serial: p.warnings for p in passes})


# How often a running session's workers are looked at for a module done or a stop asked (s).
POLL_S = 0.1


class SessionAborted(Exception):
    """calibrate_session stopped because should_stop() said so; its worker processes are ended."""


def calibrate_session(session: Session, options: DynamicOptions | None = None, *, processes: int = 1,
                      start_method: str | None = None, on_module: Callable[[str, int, int], None] | None = None,
                      should_stop: Callable[[], bool] | None = None) -> SessionResult:
    """Every module's filter (in `processes` worker processes, started by multiprocessing's
    `start_method`, its default when None), then the fusion. on_module(serial, done, total)
    follows each module's filter; should_stop() is asked meanwhile, and True ends the workers
    and raises SessionAborted."""
    options = options or DynamicOptions()
    jobs = [(m.serial, m.csv_path, options) for m in session.modules]
    report = on_module or (lambda serial, done, total: None)
    stop = should_stop or (lambda: False)
    if processes > 1 and len(jobs) > 1:
        passes = _in_processes(jobs, min(processes, len(jobs)), start_method, report, stop)
    else:
        passes = []
        for job in jobs:
            _check_stop(stop, len(passes), len(jobs))
            passes.append(module_pass(*job))
            report(job[0], len(passes), len(jobs))
    return combine([m.meta for m in session.modules], passes, options)


def _in_processes(jobs: list[tuple[str, Path, DynamicOptions]], processes: int, start_method: str | None,
                  report: Callable[[str, int, int], None], stop: Callable[[], bool]) -> list[ModulePass]:
    pool = multiprocessing.get_context(start_method).Pool(processes)
    try:
        pending = {k: pool.apply_async(module_pass, job) for k, job in enumerate(jobs)}
        done: dict[int, ModulePass] = {}
        while pending:
            _check_stop(stop, len(done), len(jobs))
            for k in [k for k, result in pending.items() if result.ready()]:
                done[k] = pending.pop(k).get()  # a worker's exception is raised here
                report(jobs[k][0], len(done), len(jobs))
            if pending:
                next(iter(pending.values())).wait(POLL_S)
        return [done[k] for k in range(len(jobs))]
    finally:
        pool.terminate()  # done, failed or stopped: no worker outlives the call
        pool.join()


def _check_stop(stop: Callable[[], bool], done: int, total: int) -> None:
    if stop():
        raise SessionAborted(f"stopped after {done} of {total} modules")


@dataclass(frozen=True)
class SessionSnapshot:
    stand: StandResult
    modules: dict[str, dict[str, float | None]]   # each module's values (flat names, report units)
    sigma: dict[str, dict[str, float | None]]


# Eight live filters at 100 Hz steps and fed 10 ms chunks ran at half real time on this
# machine. So a session's live filters step at LIVE_STEP_HZ at most: measured on 6 seeds of
# table4-exp1, a live filter stepping at 20 Hz has sigmas within 0.8 % of 100 Hz's and errors
# as honest (B1 integrates every sample whatever the step rate). And they are fed once
# FEED_INTERVAL_S of data have gathered (s), since a chunk's fixed cost outweighs its steps';
# the estimates do not depend on the chunking (calibrator.py), so only the display waits.
LIVE_STEP_HZ = 25.0
FEED_INTERVAL_S = 0.05


class SessionCalibrator:
    """The modules' live filters side by side and their fused estimate, for a display during the run.

    Every module sees the same times and angle readings; update() takes each one's outputs,
    and feeds the filters every FEED_INTERVAL_S of data; they step at LIVE_STEP_HZ at most."""

    def __init__(self, metas: Mapping[str, RunMeta], options: DynamicOptions | None = None) -> None:
        levels = {repr(m.level_check) for m in metas.values()}
        if len(levels) > 1:
            raise ValueError("the modules' metadata must carry the same level reading (the stand's)")
        self.metas = dict(metas)
        options = options or DynamicOptions()
        self.options = replace(options, step_hz=min(options.step_hz, LIVE_STEP_HZ))
        self.calibrators = {s: DynamicCalibrator(m, self.options) for s, m in self.metas.items()}
        self._level = next(iter(self.metas.values())).level_check
        self._pending: list[tuple[np.ndarray, np.ndarray, Mapping[str, npt.ArrayLike]]] = []
        self._fed_until: float | None = None   # the last sample's time the filters were fed

    def update(self, t_s: npt.ArrayLike, angles_rad: npt.ArrayLike,
               outputs: Mapping[str, npt.ArrayLike]) -> SessionSnapshot | None:
        t = np.asarray(t_s, dtype=float).reshape(-1)
        if len(t) == 0:
            return None
        self._pending.append((t, np.asarray(angles_rad, dtype=float), outputs))
        if self._fed_until is not None and t[-1] - self._fed_until < FEED_INTERVAL_S - 1e-9:  # 1 ns: rounding
            return None
        chunks, self._pending = self._pending, []
        self._fed_until = float(t[-1])
        steps = [len(c.track) for c in self.calibrators.values()]
        times, angles = np.concatenate([c[0] for c in chunks]), np.concatenate([c[1] for c in chunks])
        for serial, calibrator in self.calibrators.items():
            calibrator.update(times, angles, np.concatenate([np.asarray(c[2][serial], dtype=float) for c in chunks]))
        stepped = [len(c.track) for c in self.calibrators.values()] != steps
        return self.snapshot() if stepped else None

    def snapshot(self) -> SessionSnapshot | None:
        if any(len(c.track) == 0 for c in self.calibrators.values()):
            return None
        estimates = [filter_estimate(c) for c in self.calibrators.values()]
        joint = fuse(estimates, stand_knowledge(self._level, self.options))
        values, sigma = {}, {}
        for (serial, meta), fused in zip(self.metas.items(), joint.modules):
            values[serial], sigma[serial] = _report(meta, self.options, fused)
        latest = next(iter(self.calibrators.values())).snapshot()
        assert latest is not None  # every calibrator has a step (checked above)
        stand = StandResult.from_joint(joint, self._level is not None, tuple(self.metas), {}, latest.t_s, 0)
        return SessionSnapshot(stand, values, sigma)

