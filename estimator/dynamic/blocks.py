"""Blocks B1 and B2 of the seed's Fig. 4, for the exact model of METHOD.md.

B1 re-projects the measured outputs into the horizon frame H with the angle readings
and the current estimates, and integrates the acceleration of point O,

    a_H = C_H2 f_hat g + g_H,   f_hat = M^-1 diag(1/K) (W - W0),

into the velocity V (trapezoidal rule at the sample rate). With the readings split off,

    C_H2 = A C0 B,   A = Rz(dpsi) Ry(dtheta_c),   C0 = Ry(l1_reading) Rx(l2_reading),   B = Rx(dlambda2),

so the velocity increment over a filter step is an exact function of the estimates and of
two sums that depend on the recorded data only:

    S0 = sum w_s C0_s,   T = sum w_s C0_s (x) (W_s - W0_nom)        (w_s: trapezoid weights)
    dV = g A (T : Q - S0 Q dW0) + g_H sum w_s,   Q = B M^-1 diag(1/K).

B1 therefore costs one vectorised pass over the samples per chunk plus 3x3 algebra per
filter step, whatever the estimates do in between.

With the nonlinearity block (DynamicOptions(nonlinearity=True)) the outputs are inverted to
first order in K_ij, f_hat = M^-1 (diag(1/K) (W - W0) - n(f_lin)) with f_lin = N (W - W0): the
neglected term is O(K_ij^2) ~ 1e-5 g. n(f_lin) is quadratic in the outputs, so one more data
sum keeps the step's cost independent of the estimates:

    X = sum w_s C0_s (x) w_s (x) w_s,   w_s = W_s - W0_nom,     u -= sum_ij K_ij (G[:, :, i, j] P[:, i]),
    G[a, b, i, j] = sum w_s C0_s[a, b] f_lin_i f_lin_j = N_ik N_jl Xc[a, b, k, l]   (Xc: X about W0_hat).

B2 gives the velocity of O from the readings (rates from differences of readings) and the estimated lever arm,

    V_B2 = A C0 (w_reading x B R),   w_reading = (l2', cos(l2_r) l1', -sin(l2_r) l1'),

using Rx(l2_r + dlambda2)^T = B^T Rx(l2_r)^T, so the platter rate of the true angles is
B^T w_reading.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import platter_rate
from ..nominal import Nominal
from .layout import I_DLAMBDA2, I_DPSI, I_DTHETA, N_PARAMS, SL_ANGLES, SL_DR, SL_K, SL_KIJ, SL_W0


@dataclass(frozen=True)
class StepSums:
    """B1's data sums of consecutive filter steps (m steps)."""

    S0: np.ndarray        # (m, 3, 3)   sum of w_s C0_s, s
    T: np.ndarray         # (m, 3, 3, 3) sum of w_s C0_s[i, j] (W_s - W0_nom)[k], mV s
    duration: np.ndarray  # (m,) sum of w_s = step length, s
    dt2: np.ndarray       # (m,) sum of dt^2 over the step's intervals (noise of the integral), s^2
    X: np.ndarray | None = None  # (m, 3, 3, 3, 3) sum of w_s C0_s[i, j] w_s[k] w_s[l], mV^2 s (nonlinearity only)


def base_rotation(angles: np.ndarray) -> np.ndarray:
    """C0 = Ry(l1) Rx(l2) of the readings, (n, 3, 3), written out: model.rot_y @ rot_x build
    general stacks of rotations and cost more than a live chunk's filter step."""
    c1, s1 = np.cos(angles[:, 0]), np.sin(angles[:, 0])
    c2, s2 = np.cos(angles[:, 1]), np.sin(angles[:, 1])
    c0 = np.empty((len(angles), 3, 3))
    c0[:, 0, 0], c0[:, 0, 1], c0[:, 0, 2] = c1, s1 * s2, s1 * c2
    c0[:, 1, 0], c0[:, 1, 1], c0[:, 1, 2] = 0.0, c2, -s2
    c0[:, 2, 0], c0[:, 2, 1], c0[:, 2, 2] = -s1, c1 * s2, c1 * c2
    return c0


def step_sums(t: np.ndarray, angles: np.ndarray, outputs_minus_nominal: np.ndarray, ends: np.ndarray,
              quadratic: bool = False) -> StepSums:
    """Trapezoidal sums over the intervals of each step (with `quadratic`, also X).

    Sample 0 is where the previous step ended; step j covers the intervals from
    ends[j-1] (or 0) to ends[j]. `ends` is strictly increasing; samples after ends[-1] are ignored.
    """
    n = int(ends[-1]) + 1
    t, angles, outputs_minus_nominal = t[:n], angles[:n], outputs_minus_nominal[:n]
    c0 = base_rotation(angles)
    w = outputs_minus_nominal
    columns = [c0.reshape(n, 9), (c0[:, :, :, None] * w[:, None, None, :]).reshape(n, 27)]
    if quadratic:
        columns.append((c0[:, :, :, None, None] * (w[:, :, None] * w[:, None, :])[:, None, None]).reshape(n, 81))
    y = np.concatenate(columns, axis=1)
    dt = np.diff(t)
    per_interval = (y[:-1] + y[1:]) * (0.5 * dt)[:, None]
    starts = np.concatenate([[0], ends[:-1]])
    sums = np.add.reduceat(per_interval, starts, axis=0)
    return StepSums(sums[:, :9].reshape(-1, 3, 3), sums[:, 9:36].reshape(-1, 3, 3, 3),
                    np.add.reduceat(dt, starts), np.add.reduceat(dt**2, starts),
                    sums[:, 36:].reshape(-1, 3, 3, 3, 3) if quadratic else None)


def _rx(a: float) -> np.ndarray:
    # Scalar rotations for the per-step 3x3 algebra: model.rot_* are built for arrays of
    # angles, and their generality costs more than the rest of a step.
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def inverse3(m: np.ndarray) -> np.ndarray:
    """The inverse of a 3x3 matrix by its adjugate; np.linalg.inv's overhead is ~4x this."""
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    ca, cb, cc = e * i - f * h, f * g - d * i, d * h - e * g
    inverse: np.ndarray = np.array([[ca, c * h - b * i, b * f - c * e], [cb, a * i - c * g, c * d - a * f],
                                    [cc, b * g - a * h, a * e - b * d]]) / (a * ca + b * cb + c * cc)
    return inverse


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of 3-vectors, or of stacks of them along the last axis; np.cross's generality
    costs ~40 us a call."""
    if a.ndim == b.ndim == 1:   # one step's: the filter's loop, where the stacks' indexing would dominate
        return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def skew(w: np.ndarray) -> np.ndarray:
    """[w]x of one 3-vector (3, 3), or of each row of an (m, 3) array (m, 3, 3)."""
    k = np.zeros((*w.shape[:-1], 3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return k


def apply(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """m v for a matrix or a stack of them and a vector or a stack of them (matmul pairs the stacks)."""
    out: np.ndarray = (m @ v[..., None])[..., 0]
    return out


@dataclass(frozen=True)
class Projection:
    """The estimate-dependent matrices of B1 and B2 at one parameter vector p."""

    Rz: np.ndarray      # Rz(dpsi)
    Ry: np.ndarray      # Ry(dtheta_c)
    A: np.ndarray       # Rz Ry
    B: np.ndarray       # Rx(dlambda2)
    P: np.ndarray       # B M^-1
    N: np.ndarray       # M^-1 diag(1/K)
    Q: np.ndarray       # B M^-1 diag(1/K) = B N
    dw0: np.ndarray     # W0_hat - W0_nominal, mV
    inv_one_plus_k: np.ndarray  # 1 / (1 + dK/K_nom)
    lever: np.ndarray   # R_nominal + dR, m
    m_inv: np.ndarray   # M^-1
    kij: np.ndarray | None  # K_ij (1/g), None without the nonlinearity block

    @classmethod
    def at(cls, p: np.ndarray, nominal: Nominal) -> Projection:
        rz, ry, b = _rz(p[I_DPSI]), _ry(p[I_DTHETA]), _rx(p[I_DLAMBDA2])
        ax, ay, bx, bz, gy, gz = p[SL_ANGLES]
        m_inv = inverse3(np.array([[1.0, -ay, bz], [ax, 1.0, -gz], [-bx, gy, 1.0]]))  # M of model.py
        n = m_inv / (nominal.K * (1.0 + p[SL_K]))
        kij = p[SL_KIJ].reshape(3, 3) if len(p) > N_PARAMS else None
        return cls(rz, ry, rz @ ry, b, b @ m_inv, n, b @ n, p[SL_W0] * nominal.K, 1.0 / (1.0 + p[SL_K]),
                   nominal.R_m + p[SL_DR], m_inv, kij)


# The functions below take one step's sums (S0 (3, 3), T (3, 3, 3), X (3, 3, 3, 3)) or a stack
# of steps' (leading axes), and return one result or a stack: the refinement pass, whose
# linearisation point is fixed, computes a whole batch of steps in one call.


def centred_products(S0: np.ndarray, T: np.ndarray, X: np.ndarray, dw0: np.ndarray) -> np.ndarray:
    """Xc = sum w_s C0_s (x) (w_s - dW0) (x) (w_s - dW0) from the sums about W0_nom."""
    xc: np.ndarray = (X - T[..., None] * dw0 - T[..., None, :] * dw0[:, None]
                      + S0[..., None, None] * (dw0[:, None] * dw0))
    return xc


def force_products(S0: np.ndarray, T: np.ndarray, X: np.ndarray, x: Projection) -> np.ndarray:
    # Matrix products, not einsum: einsum's path search costs more than the whole step.
    """G[a, b, i, j] = sum w_s C0_s[a, b] f_lin_i f_lin_j, g^2 s."""
    g: np.ndarray = x.N @ centred_products(S0, T, X, x.dw0) @ x.N.T
    return g


def projected_sum(S0: np.ndarray, T: np.ndarray, Q: np.ndarray, dw0: np.ndarray) -> np.ndarray:
    """sum w_s C0_s Q (W_s - W0_hat) = T : Q - S0 Q dW0 from the sums about W0_nom."""
    u: np.ndarray = T.reshape(*T.shape[:-3], 3, 9) @ Q.reshape(9) - S0 @ (Q @ dw0)
    return u


def specific_force_sum(S0: np.ndarray, T: np.ndarray, x: Projection, X: np.ndarray | None = None) -> np.ndarray:
    """u = T : Q - S0 Q dW0 = sum w_s C0_s B f_hat_s: the step's integrated specific force, g s.

    With the nonlinearity block (x.kij set, X given) less sum w_s C0_s P n(f_lin_s)."""
    u = projected_sum(S0, T, x.Q, x.dw0)
    if x.kij is not None:
        assert X is not None  # the nonlinearity block comes with its sums
        g_prod = force_products(S0, T, X, x)
        u -= g_prod.reshape(*g_prod.shape[:-4], 3, 27) @ (x.P[:, :, None] * x.kij).reshape(27)
    return u


def velocity_increment(S0: np.ndarray, T: np.ndarray, duration: float | np.ndarray, x: Projection, g: float,
                       X: np.ndarray | None = None) -> np.ndarray:
    """B1's velocity increment (m/s, H frame) of a step with data sums S0, T (and X, nonlinearity only)."""
    dv: np.ndarray = g * (specific_force_sum(S0, T, x, X) @ x.A.T)
    dv[..., 0] -= g * np.asarray(duration)  # g_H = (-g, 0, 0)
    return dv


def reading_rates(t: np.ndarray, angles: np.ndarray, at: np.ndarray,
                  half_window_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Readings at times `at` and their rates from the difference of readings +-half_window_s away.

    Readings are interpolated linearly, so missing samples and any sample rate work.
    """
    return reading_motion(t, angles, at, half_window_s)[:2]


def reading_motion(t: np.ndarray, angles: np.ndarray, at: np.ndarray,
                   half_window_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """reading_rates and the second differences of the same readings (rad/s^2), each (m, 2)."""
    h = half_window_s

    times = np.concatenate([at - h, at, at + h])
    before, now, after = np.stack([np.interp(times, t, angles[:, k]) for k in (0, 1)], axis=-1).reshape(3, -1, 2)
    return now, (after - before) / (2 * h), (after - 2 * now + before) / h**2


def b2_velocity(c0: np.ndarray, w_reading: np.ndarray, x: Projection) -> np.ndarray:
    """V of point O in H (m/s) from the readings and the estimated lever arm (one step end or a stack)."""
    v: np.ndarray = apply(c0, cross3(w_reading, x.B @ x.lever)) @ x.A.T
    return v


def platter_rate_of_readings(angle_now: np.ndarray, rate: np.ndarray) -> np.ndarray:
    return platter_rate(angle_now[..., 1], rate[..., 0], rate[..., 1])
