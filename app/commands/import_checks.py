"""What `triadcal import` notices about a column map while it reads: a constant channel, outputs
a triad in gravity would not give with the nominal scale, angle columns that look like outputs;
and, for counts without a datasheet, the nominal scale and zero taken from the data."""
from __future__ import annotations

import numpy as np

from triadcal.estimator.plausibility import PLAUSIBLE_G, implausible

OUTPUTS = ("wx", "wy", "wz")
ANGLES = ("lambda1_deg", "lambda2_deg")
SMOOTHING_SAMPLES = 64   # the noise of the extremes drops by 8
MAX_ANGLE_DEG = 1000.0   # a two-axis stand's reading stays within a few turns; an output in mV does not


def _smoothed(values: np.ndarray) -> np.ndarray:
    """A moving mean, so that the outputs' extremes are the positions' and not the noise's."""
    window = min(SMOOTHING_SAMPLES, len(values))
    smoothed: np.ndarray = np.convolve(values, np.ones(window) / window, mode="valid")
    return smoothed


class ImportChecks:
    """Fed every block's columns by name; says what looks wrong once the file is read."""

    def __init__(self, K: tuple[float, float, float] | None, W0: tuple[float, float, float] | None) -> None:
        self.K, self.W0 = K, W0
        self.low: dict[str, float] = {}
        self.high: dict[str, float] = {}
        self.rows = self.off = 0

    def add(self, columns: dict[str, np.ndarray]) -> None:
        for name in (*OUTPUTS, *ANGLES):
            if name in columns:
                values = _smoothed(columns[name]) if name in OUTPUTS else columns[name]
                self.low[name] = min(self.low.get(name, np.inf), float(values.min()))
                self.high[name] = max(self.high.get(name, -np.inf), float(values.max()))
        outputs = np.column_stack([columns[n] for n in OUTPUTS])
        self.rows += len(outputs)
        if self.K is not None and self.W0 is not None:
            f = (outputs - np.asarray(self.W0)) / np.asarray(self.K)
            self.off += int(implausible(np.linalg.norm(f, axis=1)).sum())

    def constant(self) -> list[str]:
        return [n for n in OUTPUTS if self.low[n] == self.high[n]]

    def nominal_from_data(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """K = half the range and W0 = the middle of each output: each axis saw +-1 g (multi-position data)."""
        K = tuple((self.high[n] - self.low[n]) / 2 for n in OUTPUTS)
        W0 = tuple((self.high[n] + self.low[n]) / 2 for n in OUTPUTS)
        return (K[0], K[1], K[2]), (W0[0], W0[1], W0[2])

    def warnings(self, unit: str) -> list[str]:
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
