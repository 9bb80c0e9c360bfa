"""Running noise levels of a recording, from differences of consecutive samples.

The motion is smooth, so at 100 Hz and above the second difference of an output and
the third difference of an angle reading are noise alone: var(d2) = 6 sigma^2 and
var(d3) = 20 sigma^2 for white noise. The estimate at a sample uses the samples up to
it only, so a live run and a file give the same numbers.
"""
from __future__ import annotations

import numpy as np

_D2 = np.array([1.0, -2.0, 1.0])
_D3 = np.array([1.0, -3.0, 3.0, -1.0])


def _backward_difference_squares(x: np.ndarray, stencil: np.ndarray, first: int, last: int) -> np.ndarray:
    """Squared backward differences ending at samples first..last of x (n, c): (last - first + 1, c)."""
    k = len(stencil) - 1
    window = x[first - k:last + 1]
    d = sum(c * window[k - i:len(window) - i] for i, c in enumerate(stencil))
    return np.asarray(d**2)


class NoiseMeter:
    """Cumulative sums of squared differences of outputs (mV) and angle readings (rad)."""

    def __init__(self) -> None:
        self.next_index = 3          # buffer index of the next sample to count
        self.output_sum = np.zeros(3)
        self.angle_sum = 0.0
        self.count = 0

    def shift(self, dropped: int) -> None:
        self.next_index -= dropped

    def cumulative(self, outputs: np.ndarray, angles: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per end index: (output sigma^2 (m, 3) in mV^2, angle sigma^2 (m,) in rad^2), and advance."""
        first, last = self.next_index, int(ends[-1])
        if last < first:
            n = np.full(len(ends), self.count)
            return self._levels(self.output_sum[None, :], np.array([self.angle_sum]), n)
        d2 = np.cumsum(_backward_difference_squares(outputs, _D2, first, last), axis=0)
        d3 = np.cumsum(_backward_difference_squares(angles, _D3, first, last).sum(axis=1))
        at = np.asarray(ends) - first
        inside = at >= 0
        out_sum = self.output_sum + np.where(inside[:, None], d2[np.maximum(at, 0)], 0.0)
        ang_sum = self.angle_sum + np.where(inside, d3[np.maximum(at, 0)], 0.0)
        n = self.count + np.where(inside, at + 1, 0)
        self.output_sum, self.angle_sum, self.count = out_sum[-1], ang_sum[-1], int(n[-1])
        self.next_index = last + 1
        return self._levels(out_sum, ang_sum, n)

    @staticmethod
    def _levels(out_sum: np.ndarray, ang_sum: np.ndarray, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = np.maximum(n, 1)
        return out_sum / (6.0 * n[:, None]), ang_sum / (2 * 20.0 * n)
