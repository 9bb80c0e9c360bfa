"""The two clocks in the filter: offset and drift between the angle and output streams.

METHOD.md section 9: the outputs of the row stamped t were taken at true time t (1 - d),
its angles read at t - o, so the readings that belong to that row's outputs are the ones
at t + L(t), with the lag L = o - d t (derivation: docs/dynamic.md section 8).

B1 and B2 interpolate the readings at t + L along a lag line (o_b, d_b) that is moved to
the estimate only when the two part by more than REFRESH_S, so that a step's data sums stay
one vectorised pass; what is left, L_hat - L_b, enters to first order through

    d C0(t + L)/dL = C0 [w]x                      (w: the platter rate of the readings)
    d V_B1/dL = g A sum_s w_s C0_s [w]x Q (W_s - W0_hat)   (w held at the step's mean)
    d V_B2/dL = A C0 (w x (w x B R) + w' x B R)

and d/dd = -t d/dL. The module's clock also stretches time: in its seconds the velocity
is (1 - d) V and its rate (1 - d)^2 a, so B1's increment is scaled by (1 - d)^2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .blocks import Projection, cross3, projected_sum

# The largest lag the filter follows (s): steps wait for readings this far past their time,
# and a lag beyond it is a run the filter cannot pull in (calibrator.TimingError).
MAX_LAG_S = 0.1
# The lag line moves to the estimate when they part by more than this (s); the first-order
# correction leaves (w dL)^2 / 2 < 1e-6 rad at the law's 1.6 rad/s.
REFRESH_S = 5e-4


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


@dataclass
class LagLine:
    """L_b(t) = offset_s - drift t: where B1 and B2 read the angles."""

    offset_s: float
    drift: float

    def at(self, t: np.ndarray | float) -> np.ndarray:
        return self.offset_s - self.drift * np.asarray(t)

    def reading_times(self, t: np.ndarray) -> tuple[np.ndarray, bool]:
        """t + L_b(t) within +-MAX_LAG_S, and whether the bound clipped it."""
        lag = self.at(t)
        clipped = bool(np.any(np.abs(lag) > MAX_LAG_S))
        return t + np.clip(lag, -MAX_LAG_S, MAX_LAG_S), clipped

    def parts_from(self, offset_s: float, drift: float, t: float) -> float:
        """The estimate's lag less this line's at t, s."""
        return (offset_s - drift * t) - float(self.at(t))


def b1_lag_rate(S0: np.ndarray, T: np.ndarray, x: Projection, w_mean: np.ndarray, g: float) -> np.ndarray:
    """d(B1's velocity increment)/dL for one step's sums at its mean platter rate, m/s per s."""
    # The K_ij term is O(K_ij) of this small correction: left out.
    return g * (x.A @ projected_sum(S0, T, skew(w_mean) @ x.Q, x.dw0))


def b2_lag_rate(c0: np.ndarray, w: np.ndarray, w_dot: np.ndarray, x: Projection) -> np.ndarray:
    """d V_B2/dL at one step's end, m/s per s."""
    arm = x.B @ x.lever
    return x.A @ (c0 @ (cross3(w, cross3(w, arm)) + cross3(w_dot, arm)))


def timing_columns(lag_rate: np.ndarray, t_s: float) -> np.ndarray:
    """(3, 2): derivatives by the offset (s) and the drift (fraction) of a lag effect at t."""
    return np.stack([lag_rate, -t_s * lag_rate], axis=1)
