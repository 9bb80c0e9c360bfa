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

The data's parts are computed once a batch: B1's derivative is B1 itself on the sums with
C0 replaced by C0 [w]x (LaggedSums), so a step's corrected increment is B1 on S0 + dL S0',
T + dL T'; B2's is A (C0 ([w]x^2 + [w']x)) B R with the bracket per step end (b2_lag_matrices).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .blocks import Projection, StepSums, projected_sum, skew

# The largest lag the filter follows (s): steps wait for readings this far past their time,
# and a lag beyond it is a run the filter cannot pull in (calibrator.TimingError).
MAX_LAG_S = 0.1
# The lag line moves to the estimate when they part by more than this (s); the first-order
# correction leaves (w dL)^2 / 2 < 1e-6 rad at the law's 1.6 rad/s.
REFRESH_S = 5e-4


@dataclass
class LagLine:
    """L_b(t) = offset_s - drift t: where B1 and B2 read the angles."""

    offset_s: float
    drift: float

    def reading_times(self, t: np.ndarray) -> tuple[np.ndarray, bool]:
        """t + L_b(t) within +-MAX_LAG_S, and whether the bound clipped it."""
        lag = self.offset_s - self.drift * t
        clipped = max(abs(float(lag[0])), abs(float(lag[-1]))) > MAX_LAG_S   # a line: largest at an end
        return t + (np.clip(lag, -MAX_LAG_S, MAX_LAG_S) if clipped else lag), clipped

    def parts_from(self, offset_s: float, drift: float, t: float) -> float:
        """The estimate's lag less this line's at t, s."""
        return (offset_s - self.offset_s) - (drift - self.drift) * t


class LaggedSums:
    """B1's data sums of a batch of steps and their derivatives by the lag, S0' = S0 [w]x and
    T'[i, l, k] = sum_j T[i, j, k] [w]x[j, l] at each step's mean platter rate w."""

    def __init__(self, sums: StepSums, w_mean: np.ndarray) -> None:
        k = skew(w_mean)
        self.sums = sums
        self.dS0 = sums.S0 @ k
        self.dT = np.swapaxes(k, 1, 2)[:, None] @ sums.T    # dT[m, i, l, k] = sum_j T[m, i, j, k] k[m, j, l]

    def shifted(self, j: int, lag_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Step j's S0 and T with the readings taken lag_s later, to first order."""
        return self.sums.S0[j] + lag_s * self.dS0[j], self.sums.T[j] + lag_s * self.dT[j]

    def lag_rate_ahead(self, j: int | np.ndarray, x: Projection, g: float) -> np.ndarray:
        """d(B1's increment of step j)/dL, m/s per s (for an array of steps, a stack), from the next
        step's sums scaled to step j's length, as Phi_j is (errormodel.b1_linearised). The K_ij
        term is O(K_ij) of this small correction: left out."""
        scale = np.asarray(self.sums.duration[j] / self.sums.duration[j + 1])[..., None]
        u: np.ndarray = g * scale * (projected_sum(self.dS0[j + 1], self.dT[j + 1], x.Q, x.dw0) @ x.A.T)
        return u


def b2_lag_matrices(c0: np.ndarray, w: np.ndarray, w_dot: np.ndarray) -> np.ndarray:
    """C0 ([w]x [w]x + [w']x) at each step end, (m, 3, 3): the data's part of d V_B2/dL."""
    k = skew(w)
    matrices: np.ndarray = c0 @ (k @ k + skew(w_dot))
    return matrices


def b2_lag_rate(lag_matrix: np.ndarray, x: Projection) -> np.ndarray:
    """d V_B2/dL at one step's end (or a stack of them), m/s per s: A C0 (w x (w x B R) + w' x B R)."""
    rate: np.ndarray = (lag_matrix @ (x.B @ x.lever)) @ x.A.T
    return rate


def timing_columns(lag_rate: np.ndarray, t_s: float | np.ndarray, out: np.ndarray) -> None:
    """Into out (3, 2), or a stack of them: the derivatives by the offset (s) and the drift (a
    fraction) of a lag effect at t."""
    out[..., 0] = lag_rate
    out[..., 1] = -np.asarray(t_s)[..., None] * lag_rate
