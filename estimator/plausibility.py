"""Is a run a triad's readings in gravity at all? Checked before any method fits it.

With the run's nominal scale and zero, every sample gives a specific force f = (W - W0)/K.
On a rotary stand in gravity |f| stays near 1 g (the stand's own accelerations are a few
hundredths of a g), so:

- a cell further than ABSURD_G from the nominal zero is a corrupt value (1e300, a stray
  count): the run is refused, naming its row and column, before it turns into inf or NaN;
- many samples with |f| outside PLAUSIBLE_G mean the outputs are not in the unit or scale
  the sidecar says (half the rows in V instead of mV): refused with the count and the first
  row; a few such samples (a knock, a handheld move) are only warned about.

After a static or scalar fit, each dwell's mean must sit on the fit within what the run's
noise explains (check_fit_residuals): the noise of a mean is the per-sample noise over the
root of its samples, and MISFIT_FLOOR_G covers the stand's angle sensors and the model.

Free-hand dwell means can scatter about the scalar fit by more than white noise explains (the
noise's slow part, the model): where their chi^2 says so, screen_dwells measures that scatter
robustly (the median residual sets it, so a dwell with motion in it cannot widen it); it drops
each dwell beyond SCREEN_Z of what noise and scatter explain.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.stats import chi2

from .dwell import CalibrationInputError, Dwell
from .runfile import CSV_HEADER, RunData

ABSURD_G = 100.0
PLAUSIBLE_G = (0.2, 3.0)  # |f| with the nominal scale and zero; wide: a datasheet zero may be off by half a g
REFUSED_FRACTION = 0.05  # more implausible samples than this: the unit or nominal is wrong
MISFIT_FLOOR_G = 1e-3  # a dwell mean may miss the fit by this much: 2' of angle-sensor error is 0.6 mg
MISFIT_WARNED, MISFIT_REFUSED = 5.0, 50.0  # a dwell's misfit over what noise and the floor explain
SCREEN_Z = 4.0  # a still dwell of 40 passes this with probability 0.997


def implausible(norm_g: np.ndarray) -> np.ndarray:
    """Which samples' |f| (g, with the nominal scale and zero) a triad in gravity would not read."""
    lo, hi = PLAUSIBLE_G
    off: np.ndarray = (norm_g < lo) | (norm_g > hi)
    return off


def check_run(run: RunData, first_row: int = 2) -> list[str]:
    """Warnings for a usable run; raises CalibrationInputError for a run no method should fit.

    first_row: the file's row number of the run's first sample (for a block of a longer run)."""
    nominal = run.meta.nominal()
    unit = nominal.output_unit
    K, W0 = np.asarray(nominal.K), np.asarray(nominal.W0)
    f = (run.outputs - W0) / K
    absurd = ~(np.abs(f) <= ABSURD_G)
    if absurd.any():
        row, axis = (int(i) for i in np.argwhere(absurd)[0])
        raise CalibrationInputError(
            f"row {row + first_row}, column {CSV_HEADER[3 + axis]}: {run.outputs[row, axis]:.6g} {unit} is "
            f"{f[row, axis]:.3g} g with the nominal scale ({K[axis]:g} {unit}/g, zero {W0[axis]:g} {unit}); "
            "not a reading of this triad")
    norm = np.linalg.norm(f, axis=1)
    off = implausible(norm)
    if not off.any():
        return []
    first = int(np.argmax(off))
    text = (f"{int(off.sum())} of {len(norm)} samples (the first at row {first + first_row}) read |f| = "
            f"{norm[first]:.3g} g with the nominal scale ({', '.join(f'{k:g}' for k in K)} {unit}/g, zero "
            f"{', '.join(f'{w:g}' for w in W0)} {unit}), where a triad in gravity reads about 1 g")
    if off.mean() > REFUSED_FRACTION:
        raise CalibrationInputError(f"{text}: are those rows in another unit (V instead of mV?) or is the "
                                    "sidecar's nominal scale wrong?")
    return [text]


def output_noise(outputs: np.ndarray) -> np.ndarray:
    """The outputs' white noise per sample and axis, from second differences (var = 6 sigma^2); the
    median keeps moves, steps and a few bad rows out of it."""
    d2 = np.abs(np.diff(outputs, n=2, axis=0))
    noise: np.ndarray = 1.4826 * np.median(d2, axis=0) / np.sqrt(6.0)
    return noise


def check_fit_residuals(misfit_g: np.ndarray, noise_g: np.ndarray, dwells: Sequence[Dwell], counts: np.ndarray,
                        what: Sequence[str]) -> list[str]:
    """A warning, or CalibrationInputError, when a dwell's mean misses the fit by far more than noise explains.

    misfit_g: (dwells, len(what)) each dwell's residual in g, for each of `what` (an axis, or |f|);
    noise_g: the per-sample noise of each, g; counts: the samples each dwell's mean rests on."""
    misfit = np.abs(np.asarray(misfit_g, float)).reshape(len(dwells), len(what))
    explained = np.sqrt(np.square(noise_g)[None, :] / np.asarray(counts)[:, None] + MISFIT_FLOOR_G**2)
    ratio = misfit / explained
    k, axis = (int(i) for i in np.unravel_index(np.argmax(ratio), ratio.shape))
    if ratio[k, axis] <= MISFIT_WARNED:
        return []
    d = dwells[k]
    off = int((ratio.max(axis=1) > MISFIT_WARNED).sum())
    text = (f"dwell {k + 1} of {len(dwells)} (rows {d.start + 2}-{d.stop + 1}, from {d.start_s:.1f} s): "
            f"{what[axis]} misses the fit by {misfit[k, axis] * 1e3:.3g} mg, {ratio[k, axis]:.0f} times the "
            f"{explained[k, axis] * 1e3:.2g} mg that noise explains (the run's {noise_g[axis] * 1e3:.3g} mg a sample "
            f"over {int(counts[k])} samples, and {MISFIT_FLOOR_G * 1e3:g} mg for the model); {off} dwell(s) beyond "
            f"{MISFIT_WARNED:g} times")
    if ratio[k, axis] > MISFIT_REFUSED:
        raise CalibrationInputError(f"{text}: rows in another unit, a position the angle readings do not show, "
                                    "or motion within the dwell?")
    return [text]


@dataclass(frozen=True)
class DwellScreen:
    """Which dwells a scalar fit keeps, the dwell-to-dwell scatter floor and why each other went."""

    keep: np.ndarray           # (dwells,) bool
    floor_g: float             # scatter of a dwell mean beyond its white noise, g
    misfit_g: np.ndarray       # |misfit| of each dwell, g
    z: np.ndarray              # |misfit| / sqrt(sigma^2 + floor^2)
    reasons: dict[int, str]    # dropped dwell index -> one line

    @property
    def dropped(self) -> list[int]:
        return [int(k) for k in np.flatnonzero(~self.keep)]


def scatter_floor(misfit_g: np.ndarray, sigma_g: np.ndarray) -> float:
    """The floor f (g) for which the median of misfit^2 / (sigma^2 + f^2) is chi2(1)'s median; 0 where
    white noise explains the median already. sigma_g: each residual's noise, leverage included."""
    r2, s2 = np.square(misfit_g), np.square(sigma_g)
    target = float(chi2.median(1))

    def excess(f: float) -> float:
        return float(np.median(r2 / (s2 + f * f))) - target

    if excess(0.0) <= 0:
        return 0.0
    return float(brentq(excess, 0.0, float(np.sqrt(r2.max() / target)) + 1e-12))  # there each ratio <= target


def screen_dwells(misfit_g: np.ndarray, sigma_g: np.ndarray, leverage: np.ndarray,
                  keep: np.ndarray | None = None) -> DwellScreen:
    """Each dwell's |f| misfit against its own noise (sigma_g) and the scatter floor the kept dwells show.

    leverage: each dwell's hat-matrix diagonal in the fit. A kept dwell pulls the fit towards it, so its
    residual varies by (1 - h) of its noise; a dropped one is predicted with (1 + h): the test is the
    same for a dwell whether the fit holds it or not, and one outlier cannot hide in a small fit."""
    misfit, sigma = np.abs(np.asarray(misfit_g, float)), np.asarray(sigma_g, float)
    kept = np.ones(len(misfit), bool) if keep is None else keep
    h = np.clip(np.asarray(leverage, float), 0.0, 0.99)
    factor = np.sqrt(np.where(kept, 1.0 - h, 1.0 + h))
    studentized = (misfit / factor)[kept]
    # white noise explains the kept dwells unless their chi^2 is significant at 99 % (dof: sum of 1 - h)
    white = float(np.sum(np.square(studentized / sigma[kept]))) <= chi2.ppf(0.99, max(1.0, float((1 - h[kept]).sum())))
    floor = 0.0 if white else scatter_floor(studentized, sigma[kept])
    explained = np.sqrt(sigma**2 + floor**2)
    z = misfit / (explained * factor)
    reasons = {int(k): (f"|f| misses the fit by {misfit[k] * 1e3:.3g} mg, {z[k]:.1f} times what its noise "
                        f"({sigma[k] * 1e3:.2g} mg) and the dwells' scatter ({floor * 1e3:.2g} mg) explain: not still")
               for k in np.flatnonzero(z > SCREEN_Z)}
    return DwellScreen(z <= SCREEN_Z, floor, misfit, z, reasons)
