"""What `triadcal import` notices about a column map while it reads: a constant channel, outputs
a triad in gravity would not give with the nominal scale, angle columns that look like outputs,
cells no triad outputs (refused, naming the row); and, for counts without a datasheet, the nominal
scale and zero taken from the data.

The nominal from the data rests on still periods: the outputs are cut into windows of
STILL_WINDOW samples, each summed up by its median (which one corrupt cell does not move) and its
spread; a window whose spread is within STILL_FACTOR of the quiet windows' is still. Each axis's
+-1 g are the 1st and 99th percentiles of the still medians, so a few bad windows do not set them.
"""
from __future__ import annotations

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.estimator.nominal import Triple, nominal_problem
from triadcal.estimator.plausibility import ABSURD_G, PLAUSIBLE_G, implausible

OUTPUTS = ("wx", "wy", "wz")
ANGLES = ("lambda1_deg", "lambda2_deg")
MAX_ANGLE_DEG = 1000.0   # a two-axis stand's reading stays within a few turns; an output in mV does not
MAX_COUNT = 2.0**32      # no ADC's word holds more; a larger "count" is damage
STILL_WINDOW = 16        # samples a window's median rests on
QUIET_PERCENTILE = 25.0  # the quiet windows' spread: most windows of a multi-position run are still
STILL_FACTOR = 4.0
LEVEL_PERCENTILES = (1.0, 99.0)
MIN_SPAN_RATIO = 0.5     # the three axes share a datasheet: one whose levels span less was not turned over


class ImportChecks:
    """Fed every block's columns by name; says what looks wrong once the file is read.

    K, W0: the nominal given (None: it is to be taken from the data); name: the file's, for messages."""

    def __init__(self, K: Triple | None, W0: Triple | None, unit: str, name: str) -> None:
        self.K, self.W0, self.unit, self.name = K, W0, unit, name
        self.low: dict[str, float] = {}
        self.high: dict[str, float] = {}
        self.rows = self.off = 0
        self._carry = np.empty((0, 3))
        self._windows: list[np.ndarray] = []  # per window: medians (3), spreads (3), minima (3), maxima (3)

    def add(self, columns: dict[str, np.ndarray]) -> None:
        for name in (*OUTPUTS, *ANGLES):
            if name in columns:
                self.low[name] = min(self.low.get(name, np.inf), float(columns[name].min()))
                self.high[name] = max(self.high.get(name, -np.inf), float(columns[name].max()))
        outputs = np.column_stack([columns[n] for n in OUTPUTS])
        if self.K is not None and self.W0 is not None:
            f = (outputs - np.asarray(self.W0)) / np.asarray(self.K)
            self._refuse_absurd(np.abs(f) > ABSURD_G, outputs, f"{ABSURD_G:g} g from the nominal zero at the "
                                                               f"nominal scale ({self._nominal_text()})")
            self.off += int(implausible(np.linalg.norm(f, axis=1)).sum())
        elif self.unit == "counts":
            self._refuse_absurd(np.abs(outputs) > MAX_COUNT, outputs, f"{MAX_COUNT:.0f}, the largest count of "
                                                                      "any ADC's word")
            self._add_windows(outputs)
        self.rows += len(outputs)

    def _nominal_text(self) -> str:
        assert self.K is not None and self.W0 is not None
        return (f"{', '.join(f'{k:g}' for k in self.K)} {self.unit}/g, zero "
                f"{', '.join(f'{w:g}' for w in self.W0)} {self.unit}")

    def _refuse_absurd(self, absurd: np.ndarray, outputs: np.ndarray, beyond: str) -> None:
        if absurd.any():
            row, axis = (int(i) for i in np.argwhere(absurd)[0])
            raise CliError(f"{self.name}: data row {self.rows + row + 1}, column {OUTPUTS[axis]}: "
                           f"{outputs[row, axis]:.6g} {self.unit} is beyond {beyond}; not a reading of a triad: "
                           "correct or remove the row (or check --columns and --unit)")

    def _add_windows(self, outputs: np.ndarray) -> None:
        data = np.concatenate([self._carry, outputs])
        whole = len(data) // STILL_WINDOW * STILL_WINDOW
        self._summarise(data[:whole].reshape(-1, STILL_WINDOW, 3))
        self._carry = data[whole:]

    def _summarise(self, windows: np.ndarray) -> None:
        if len(windows):
            low, high = windows.min(axis=1), windows.max(axis=1)
            self._windows.append(np.hstack([np.median(windows, axis=1), high - low, low, high]))

    def constant(self) -> list[str]:
        return [n for n in OUTPUTS if self.low[n] == self.high[n]]

    def nominal_from_data(self) -> tuple[Triple, Triple]:
        """K = half the spread and W0 = the middle of each output's still levels (each axis saw +-1 g:
        multi-position data); refuses an estimate that is no sensor's, or a cell no triad reads with it."""
        if not self._windows or len(self._carry) >= STILL_WINDOW // 2:
            self._summarise(self._carry[None, :, :])
            self._carry = np.empty((0, 3))
        windows = np.vstack(self._windows)
        medians, spreads, lows, highs = (windows[:, 3 * k:3 * k + 3] for k in range(4))
        quiet = np.percentile(spreads, QUIET_PERCENTILE, axis=0)
        still = (spreads <= STILL_FACTOR * quiet).all(axis=1)
        bottom, top = np.percentile(medians[still], LEVEL_PERCENTILES, axis=0)
        K, W0 = (top - bottom) / 2, (top + bottom) / 2
        flat = [n for n, k in zip(OUTPUTS, K) if not k > MIN_SPAN_RATIO * K.max()]
        if flat:
            raise CliError(f"{self.name}: --unit counts without --K-nominal/--W0-nominal: {', '.join(flat)} did not "
                           f"turn through +-1 g in the {int(still.sum())} still periods (its levels span less than "
                           f"{MIN_SPAN_RATIO:g} of {OUTPUTS[int(np.argmax(K))]}'s), so its scale cannot be taken from "
                           "the data; give the datasheet's --K-nominal and --W0-nominal")
        problem = nominal_problem(K, W0, self.unit)
        if problem is not None:
            raise CliError(f"{self.name}: the nominal taken from the data is absurd: {problem}; give the "
                           "datasheet's --K-nominal and --W0-nominal")
        absurd = (np.maximum(np.abs(lows - W0), np.abs(highs - W0)) / K > ABSURD_G).any(axis=1)
        if absurd.any():
            first = int(np.argmax(absurd))
            rows = f"{first * STILL_WINDOW + 1}-{min((first + 1) * STILL_WINDOW, self.rows)}"
            raise CliError(f"{self.name}: data rows {rows}: a value "
                           f"more than {ABSURD_G:g} g from the zero at the scale taken from the data "
                           f"({', '.join(f'{k:.6g}' for k in K)} counts/g); not a reading of a triad: correct or "
                           "remove it, or give the datasheet's --K-nominal and --W0-nominal")
        return (float(K[0]), float(K[1]), float(K[2])), (float(W0[0]), float(W0[1]), float(W0[2]))

    def warnings(self) -> list[str]:
        unit = self.unit
        out = [f"column {n} is constant ({self.low[n]:g} {unit}) in all {self.rows} rows: is --columns right?"
               for n in self.constant()]
        if self.off:
            lo, hi = PLAUSIBLE_G
            out.append(f"{self.off} of {self.rows} samples read |f| outside {lo:g}..{hi:g} g with the nominal scale "
                       f"and zero: are wx, wy, wz outputs in {unit} (not angles, not another unit)?")
        out += [f"column {n} reaches {max(-self.low[n], self.high[n]):g}: that looks like an output, not an angle "
                "in degrees (check --columns)" for n in ANGLES
                if n in self.low and max(-self.low[n], self.high[n]) > MAX_ANGLE_DEG]
        return out
