"""The static method live: its estimate after every completed position (Qt-free).

`LiveStatic` has the live DynamicCalibrator's `update(t, angles, outputs)`, so the
procedure runner's chunks reach it the same way (app.session.jobs.acquire_trajectory), in
the job's thread. When the run time passes the end of a dwell of the plan, the static
method (estimator.static.calibrate_static) is run again on all the data so far: the same
least squares and sigmas the results step states. Until the dwells so far determine the
whole model (six positions that show every axis +g, -g and 0), the snapshot holds what they
already determine (estimator.static.static_so_far: after +x and -x, K_x and the biases of y
and z), with the same kind of u; it says "not yet" while that is nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from triadcal.estimator.dwell import CalibrationInputError
from triadcal.estimator.dynamic import Regime
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData, RunMeta
from triadcal.estimator.static import calibrate_static, static_so_far
from triadcal.estimator.trajectory import StaticPlan


@dataclass(frozen=True)
class StaticSnapshot:
    """The static estimate once `positions` dwells have ended, at run time t_s (the last one's end)."""

    t_s: float
    positions: int
    values: dict[str, float | None]  # ParameterSet.flat() names; only those determined so far
    sigma: dict[str, float | None]
    regime: Regime = Regime.STILL  # the stand stands still at every dwell
    not_yet: str = ""  # why there is no estimate yet, when there is none

    @property
    def determined(self) -> bool:
        return not self.not_yet


class LiveStatic:
    def __init__(self, plan: StaticPlan, meta: RunMeta):
        self.meta = meta
        self._dwell_ends = [end for _, end in plan.dwell_intervals()]
        self._done = 0  # dwells whose estimate was reported
        self._dt = 0.0  # the sample interval, from the chunks
        self._t: list[np.ndarray] = []
        self._angles: list[np.ndarray] = []
        self._outputs: list[np.ndarray] = []
        self.latest: CalibrationResult | None = None

    def update(self, t_s, angles_rad, outputs) -> StaticSnapshot | None:
        """One chunk; a snapshot when it completes a position, else None."""
        if len(t_s) == 0:
            return None
        self._t.append(np.asarray(t_s, float))
        self._angles.append(np.asarray(angles_rad, float))
        self._outputs.append(np.asarray(outputs, float))
        if len(t_s) > 1:
            self._dt = float(t_s[-1] - t_s[-2])
        # A dwell is complete with its last sample: the one within a sample interval of its end
        # (a run's last sample may come just before the trajectory's end).
        reached = float(t_s[-1]) + 1.01 * self._dt
        completed = self._done
        while completed < len(self._dwell_ends) and reached >= self._dwell_ends[completed]:
            completed += 1
        if completed == self._done:
            return None
        self._done = completed
        return self._estimate(self._dwell_ends[completed - 1], completed)

    def run(self) -> RunData:
        return RunData(np.concatenate(self._t), np.vstack(self._angles), np.vstack(self._outputs), self.meta)

    def _estimate(self, t_s: float, positions: int) -> StaticSnapshot:
        run = self.run()
        try:
            result = calibrate_static(run)
        except CalibrationInputError as exc:
            return self._so_far(run, t_s, positions, str(exc))
        self.latest = result
        return StaticSnapshot(t_s, positions, result.flat(), result.flat_sigma())

    @staticmethod
    def _so_far(run: RunData, t_s: float, positions: int, why_not_all: str) -> StaticSnapshot:
        try:
            so_far = static_so_far(run)
        except CalibrationInputError as exc:
            return StaticSnapshot(t_s, positions, {}, {}, not_yet=str(exc))
        if not so_far.values:
            return StaticSnapshot(t_s, positions, {}, {}, not_yet=why_not_all)
        return StaticSnapshot(t_s, positions, dict(so_far.values), dict(so_far.sigma))
