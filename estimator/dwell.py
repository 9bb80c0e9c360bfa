"""Dwell detection: the still positions of a static or free-hand multi-position run.

With angle readings, a dwell is where both readings stay constant within a tolerance
for a minimum time; the first seconds after each move are dropped so that the stand
has settled. Without them (free-hand data), a sample is still while the moving
variance of the outputs stays below a multiple of the variance seen in an initial
still period (Tedaldi, Pretto & Menegatti 2014; imu_tk's staticIntervalsDetector).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from .errors import InputError
from .model import DEG
from .runfile import RunData
from .trajectory import STATIC_PLAN_KEY

DEFAULT_MIN_DWELL_S = 5.0
DEFAULT_SETTLE_S = 1.0
FREE_HAND_MIN_DWELL_S = 0.5   # hand-held six-side data: still periods of 0.5 to 3 s (imu_tk finds them too)
MAX_TRIM_FRACTION = 0.2


class CalibrationInputError(InputError):
    """A run that a method cannot use as it is; the message says why and what is needed."""


@dataclass(frozen=True)
class Dwell:
    """One still position: samples start..stop-1 of the run."""

    start: int
    stop: int
    start_s: float
    length_s: float

    @property
    def samples(self) -> int:
        return self.stop - self.start


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of each run of True in a boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def _dwell(t: np.ndarray, start: int, stop: int) -> Dwell:
    return Dwell(start, stop, float(t[start]), float(t[stop - 1] - t[start]))


def dwells_from_angles(t: npt.ArrayLike, angles_rad: npt.ArrayLike, tolerance_deg: float = 0.01,
                       min_dwell_s: float = 5.0, settle_s: float = 1.0, window_s: float = 0.5) -> list[Dwell]:
    """Positions where both angle readings stay within tolerance_deg for at least min_dwell_s.

    A sample is steady when the readings within +-window_s/2 of it span no more than the
    tolerance; each steady run loses its first settle_s and must then hold still as a whole.
    """
    t = np.asarray(t, float)
    angles = np.asarray(angles_rad, float)
    rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 else 1.0
    size = max(3, int(round(window_s * rate)) | 1)
    tol = tolerance_deg * DEG
    span = (maximum_filter1d(angles, size, axis=0, mode="nearest")
            - minimum_filter1d(angles, size, axis=0, mode="nearest"))
    steady = (span <= tol).all(axis=1)
    dwells = []
    for start, stop in _runs(steady):
        start = int(np.searchsorted(t, t[start] + settle_s)) if start > 0 else start
        if stop - start < 2 or t[stop - 1] - t[start] < min_dwell_s:
            continue
        part = angles[start:stop]
        if (part.max(axis=0) - part.min(axis=0) > 2 * tol).any():
            continue  # a slow drift, not a position
        dwells.append(_dwell(t, start, stop))
    return dwells


class MovingVariance:
    """The norm of the per-axis variance in a centred window, and the still threshold's base.

    Computed once per run, so that a sweep over threshold multipliers costs nothing more.
    """

    def __init__(self, t: npt.ArrayLike, outputs: npt.ArrayLike, init_still_s: float = 30.0,
                 window_samples: int = 101) -> None:
        t = np.asarray(t, float)
        w = np.asarray(outputs, float)
        window = max(11, int(window_samples) | 1)
        if window >= len(w):
            raise CalibrationInputError(f"the run has {len(w)} samples, fewer than the detection window "
                                        f"of {window}")
        # Up to and including the first sample at or after init_still_s, as imu_tk counts it.
        init = min(len(t), int(np.searchsorted(t, t[0] + init_still_s)) + 1)
        if init < 3:
            raise CalibrationInputError(f"the initial still period of {init_still_s:g} s holds too few samples")
        self.t = t
        self.window = window
        self.half = window // 2
        self.init_samples = init
        self.base = float(np.linalg.norm(w[:init].var(axis=0, ddof=1)))
        centred = w - w.mean(axis=0)
        c1 = np.vstack([np.zeros(3), np.cumsum(centred, axis=0)])
        c2 = np.vstack([np.zeros(3), np.cumsum(centred**2, axis=0)])
        s1 = c1[window:] - c1[:-window]
        s2 = c2[window:] - c2[:-window]
        var = (s2 - s1**2 / window) / (window - 1)
        self.norm = np.full(len(w), np.inf)  # no full window at the ends: not still
        self.norm[self.half:len(w) - self.half] = np.linalg.norm(var, axis=1)

    def dwells(self, threshold_multiplier: float, min_samples: int = 100, trim_samples: int = 0) -> list[Dwell]:
        """Runs of still samples, each shortened by trim_samples (at most a fifth of the run) at both
        ends, of min_samples or more. The fifth keeps the short still periods of free-hand data.

        The variance of a window stays under the threshold for the first and last half second
        or so of a smooth move; trimming keeps that creep out of the dwell means (imu_tk does
        not trim).
        """
        if self.base <= 0:
            raise CalibrationInputError("the outputs do not vary at all in the initial still period; "
                                        "cannot set a threshold")
        still = self.norm < threshold_multiplier * self.base
        trims = [min(trim_samples, int(MAX_TRIM_FRACTION * (b - a))) for a, b in _runs(still)]
        runs = [(a + trim, b - trim) for (a, b), trim in zip(_runs(still), trims)]
        return [_dwell(self.t, a, b) for a, b in runs if b - a >= max(2, min_samples)]


def plan_dwell_s(run: RunData) -> float | None:
    """The dwell of the static plan the run followed, where its sidecar says (key `static_plan`)."""
    plan = run.meta.extra.get(STATIC_PLAN_KEY)
    dwell = plan.get("dwell_s") if isinstance(plan, dict) else None
    if isinstance(dwell, bool) or not isinstance(dwell, (int, float)) or not dwell > 0:
        return None
    return float(dwell)


def angle_detection_defaults(run: RunData) -> tuple[float, float]:
    """(min_dwell_s, settle_s) for the angle detector: 5 s and 1 s, shortened to half and a quarter
    of the plan's dwell when the sidecar names a shorter one, so a 5 s plan's dwells are found."""
    dwell = plan_dwell_s(run)
    if dwell is None:
        return DEFAULT_MIN_DWELL_S, DEFAULT_SETTLE_S
    return min(DEFAULT_MIN_DWELL_S, dwell / 2), min(DEFAULT_SETTLE_S, dwell / 4)


def find_dwells(run: RunData, *, detector: str = "auto", tolerance_deg: float = 0.01,
                min_dwell_s: float | None = None, settle_s: float | None = None, init_still_s: float = 30.0,
                window_samples: int = 101, threshold_multiplier: float = 6.0, trim_s: float = 1.0) -> list[Dwell]:
    """Dwells from the angle readings where present ("auto"/"angles"), else from the outputs ("signal").
    min_dwell_s and settle_s default to angle_detection_defaults(run) with angle readings, to
    FREE_HAND_MIN_DWELL_S from the signal (free-hand data holds still for 0.5 to 3 s)."""
    if detector not in ("auto", "angles", "signal"):
        raise CalibrationInputError(f"unknown dwell detector {detector!r}; use auto, angles or signal")
    if detector == "angles" and run.angles_rad is None:
        raise CalibrationInputError("the run has no angle readings; detect dwells from the signal instead")
    if run.angles_rad is not None and detector != "signal":
        plan_min_dwell_s, plan_settle_s = angle_detection_defaults(run)
        return dwells_from_angles(run.t, run.angles_rad, tolerance_deg,
                                  plan_min_dwell_s if min_dwell_s is None else min_dwell_s,
                                  plan_settle_s if settle_s is None else settle_s)
    rate = run.sample_rate_hz
    mv = MovingVariance(run.t, run.outputs, init_still_s, window_samples)
    min_dwell_s = FREE_HAND_MIN_DWELL_S if min_dwell_s is None else min_dwell_s
    return mv.dwells(threshold_multiplier, int(round(min_dwell_s * rate)), int(round(trim_s * rate)))


def require_positions(dwells: list[Dwell], needed: int, method: str) -> None:
    if len(dwells) < needed:
        shorter = "--min-dwell-s and --settle-s" if method == "static" else "--min-dwell-s and --trim-s"
        raise CalibrationInputError(f"found {len(dwells)} dwell position(s); the {method} method needs at "
                                    f"least {needed} (dwells shorter than the detection's minimum are dropped: "
                                    f"see {shorter})")


def dwell_records(dwells: list[Dwell]) -> list[dict[str, Any]]:
    """The dwells as a result file keeps them (result.extra["dwells"])."""
    return [{"start_s": d.start_s, "length_s": d.length_s, "samples": d.samples} for d in dwells]


def describe(records: list[dict[str, Any]]) -> str:
    """One line per dwell record: what the detector found, for the user to check."""
    lines = [f"{len(records)} dwell(s):"]
    lines += [f"  {k + 1:3d}  start {d['start_s']:9.2f} s  length {d['length_s']:7.2f} s  ({d['samples']} samples)"
              for k, d in enumerate(records)]
    return "\n".join(lines)


@dataclass(frozen=True)
class DwellStatistics:
    """Per-dwell means of the outputs, the covariance of each mean, and the scatter about them."""

    mean: np.ndarray          # (k, 3)
    mean_cov: np.ndarray      # (k, 3, 3): sample covariance / n
    count: np.ndarray         # (k,)
    within_ss: np.ndarray     # (3,): sum over all dwells of squared deviations from the dwell's mean
    samples: int

    def subset(self, keep: np.ndarray) -> DwellStatistics:
        """The statistics of the dwells where keep is True (within_ss and samples stay the run's)."""
        return DwellStatistics(self.mean[keep], self.mean_cov[keep], self.count[keep], self.within_ss, self.samples)


def dwell_statistics(values: npt.ArrayLike, dwells: list[Dwell], first_samples: int | None = None) -> DwellStatistics:
    """Statistics of `values` (n, m) over each dwell, or over its first `first_samples` only."""
    values = np.asarray(values, float)
    means, covs, counts, ss = [], [], [], np.zeros(values.shape[1])
    for d in dwells:
        stop = d.stop if first_samples is None else min(d.stop, d.start + first_samples)
        part = values[d.start:stop]
        mean = part.mean(axis=0)
        dev = part - mean
        n = len(part)
        means.append(mean)
        covs.append(dev.T @ dev / (n - 1) / n)
        counts.append(n)
        ss += (dev**2).sum(axis=0)
    return DwellStatistics(np.array(means), np.array(covs), np.array(counts), ss, int(sum(counts)))
