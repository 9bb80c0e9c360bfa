"""The linearised error equations of the filter (derivation: docs/dynamic.md).

State x = [dV (3), e (18)] with dV = V_B1 - V_true (H frame, m/s) and e = p_hat - p_true
(the parameter errors of layout.PARAMETERS). Over one filter step, for the exact model,

    dV_k+1 = dV_k + Phi_k e + w_k,   Phi_k = d(dV_B1 over step k) / d p_hat
    e_k+1  = e_k
    z_V    = V_B1 - V_B2 = dV - H2_k e + v_k,   H2_k = d V_B2(t_k) / d p_hat

w_k is the outputs' white noise integrated by B1 (variance g^2 sigma_f^2 sum dt^2 per
axis), v_k the error of B2's velocity from the angle-sensor noise. Phi_k and H2_k are the
exact derivatives of blocks.velocity_increment and blocks.b2_velocity at the linearisation
point (the current estimate in the live closed loop, the reference in the refinement pass);
no small-angle algebra is involved (tests check them against finite differences).

With the nonlinearity block the state has the nine K_ij after the 18 parameters. Their
columns follow from dW_i/dK_ij = K_i f_i f_j: B1's re-projected force changes by
-P e_i f_i f_j, so Phi[:, K_ij] = -g A sum_s w_s C0_s P[:, i] f_i f_j; and the term
-sum C0 P n(f_lin) that the block adds to B1 enters every other sensor column through
P, N and dW0 (forward-mode derivatives in _nonlinear_columns). B2 does not see K_ij.
"""
from __future__ import annotations

import numpy as np

from ..nominal import Nominal
from .blocks import (
    Projection,
    StepSums,
    apply,
    b2_velocity,
    centred_products,
    cross3,
    skew,
    specific_force_sum,
    velocity_increment,
)
from .layout import I_DLAMBDA2, I_DPSI, I_DTHETA, N_PARAMS, SL_ANGLES, SL_DR, SL_K, SL_KIJ, SL_W0

_EX = np.array([1.0, 0.0, 0.0])
# [e]x of the axes: e x v = v @ [e]x^T for a vector or a stack of them.
_CROSS_EX_T = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
_CROSS_EY_T = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
_CROSS_EZ_T = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
# d M / d angle is a single entry: (row, column, sign), in MISALIGNMENT_NAMES order.
_ANGLE_ENTRIES = ((1, 0, 1.0), (0, 1, -1.0), (2, 0, -1.0), (0, 2, 1.0), (2, 1, 1.0), (1, 2, -1.0))
_ANGLE_ROWS = np.array([r for r, _, _ in _ANGLE_ENTRIES])
_ANGLE_COLS = np.array([c for _, c, _ in _ANGLE_ENTRIES])
_ANGLE_SIGNS = np.array([s for _, _, s in _ANGLE_ENTRIES])


def _stand_columns(v: np.ndarray, x: Projection) -> tuple[np.ndarray, np.ndarray]:
    """d(A y)/d dpsi and d(A y)/d dtheta_c for v = A y (A = Rz Ry), v one vector or a stack."""
    return v @ _CROSS_EZ_T, (v @ x.Rz) @ _CROSS_EY_T @ x.Rz.T


def _n_params(x: Projection) -> int:
    return N_PARAMS if x.kij is None else SL_KIJ.stop


def _nonlinear_columns(S0: np.ndarray, T: np.ndarray, X: np.ndarray, x: Projection, nominal: Nominal) -> np.ndarray:
    """d u_nl / dp for u_nl = -sum_s w_s C0_s P n(f_lin_s), f_lin = N (w - dW0): (..., 3, 27).

    u_nl = -Xc : Wt with Wt[b, k, l] = sum_ij P_bi K_ij N_ik N_jl. Each parameter moves
    P, N or dW0 by a known rank-one step (the same steps as in b1_jacobian); K_ij enters linearly.
    """
    n = SL_KIJ.stop
    dP, dN, dd = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3))
    dP[I_DLAMBDA2, 1], dP[I_DLAMBDA2, 2] = -x.P[2], x.P[1]         # dP = [e_x]x P, as dB = [e_x]x B
    axes = np.arange(3)
    dd[SL_W0.start + axes, axes] = nominal.K
    dN[SL_K.start + axes, :, axes] = -x.N.T * x.inv_one_plus_k[:, None]
    # dM^-1 = -sign M^-1[:, r] M^-1[c, :] for each misalignment.
    signs = -_ANGLE_SIGNS[:, None, None]
    dP[SL_ANGLES] = signs * x.P[:, _ANGLE_ROWS].T[:, :, None] * x.m_inv[_ANGLE_COLS][:, None, :]
    dN[SL_ANGLES] = signs * x.m_inv[:, _ANGLE_ROWS].T[:, :, None] * x.N[_ANGLE_COLS][:, None, :]
    xc = centred_products(S0, T, X, x.dw0)
    assert x.kij is not None  # only called with the nonlinearity block
    kp = x.P[:, :, None] * x.kij                                   # kp[b, i, j] = P_bi K_ij
    wt = x.N.T @ kp @ x.N                                          # Wt[b] = N^T kp[b] N
    dkp = dP[:, :, :, None] * x.kij
    dwt = x.N.T @ dkp @ x.N + dN.transpose(0, 2, 1)[:, None] @ kp @ x.N + x.N.T @ kp @ dN[:, None]
    # dXc = -T (x) dd - dd (x) T + S0 (dd (x) dW0 + dW0 (x) dd), contracted with Wt.
    sym = wt + wt.transpose(0, 2, 1)
    stack = S0.shape[:-2]
    dxc_wt = (-(T.reshape(*stack, 3, 9) @ sym.reshape(9, 3)) + S0 @ (sym @ x.dw0)) @ dd.T
    cols: np.ndarray = -(xc.reshape(*stack, 3, 27) @ dwt.reshape(n, 27).T + dxc_wt)
    g_prod = x.N @ xc @ x.N.T                                      # blocks.force_products
    cols[..., SL_KIJ] = -(g_prod * x.P[:, :, None]).sum(axis=-3).reshape(*stack, 3, 9)
    return cols


def b1_jacobian(S0: np.ndarray, T: np.ndarray, x: Projection, nominal: Nominal,
                X: np.ndarray | None = None) -> np.ndarray:
    """Phi = d(B1's velocity increment)/dp for data sums S0, T (and X with the K_ij block):
    (3, n_params), or a stack of them for stacks of sums.

    With u = T : Q - S0 Q dW0 and dV = g A u - g e_xi duration, each sensor parameter
    changes Q or dW0 (dQ is rank one), the stand angles rotate A or B.
    """
    g = nominal.g_mps2
    stack = S0.shape[:-2]
    phi = np.zeros((*stack, 3, _n_params(x)))
    u = specific_force_sum(S0, T, x, X)
    phi[..., I_DPSI], phi[..., I_DTHETA] = _stand_columns(g * (u @ x.A.T), x)
    du = np.zeros_like(phi)                            # du/dp, columns of the parameters inside A u
    R = T @ x.Q.T                                      # R[i, j, l] = sum_k T[i, j, k] Q[l, k]
    sq = S0 @ x.Q
    # dlambda2: dB = [e_x]x B, so dQ = [e_x]x Q.
    du[..., I_DLAMBDA2] = (R[..., 2, 1] - R[..., 1, 2]) - S0 @ cross3(_EX, x.Q @ x.dw0)
    # dW0_i = K_nom_i db_i.
    du[..., SL_W0] = -sq * nominal.K
    # dQ/dk_i = -Q[:, i] e_i^T / (1 + k_i).
    tq = (T * x.Q).sum(axis=-2)                        # tq[a, i] = sum_j T[a, j, i] Q[j, i]
    du[..., SL_K] = -(tq - sq * x.dw0) * x.inv_one_plus_k
    # dM^-1 = -M^-1 dM M^-1, dM = sign e_r e_c^T: dQ = -sign P[:, r] N[c, :].
    U = x.P.T @ T @ x.N.T                              # U[i, r, c] = sum_jk T[i, j, k] P[j, r] N[c, k]
    sp = S0 @ x.P
    ndw = x.N @ x.dw0
    du[..., SL_ANGLES] = -_ANGLE_SIGNS * (U[..., _ANGLE_ROWS, _ANGLE_COLS] - sp[..., _ANGLE_ROWS] * ndw[_ANGLE_COLS])
    if x.kij is not None:
        assert X is not None  # the nonlinearity block comes with its sums
        du += _nonlinear_columns(S0, T, X, x, nominal)
    phi[..., I_DLAMBDA2:] = g * (x.A @ du[..., I_DLAMBDA2:])
    return phi


def b1_linearised(sums: StepSums, j: int | np.ndarray, x: Projection, nominal: Nominal,
                  own: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """B1's velocity increment of step j at the estimate, and Phi_j (for an array of steps j, their
    stacks); `own`: step j's S0 and T when they differ from sums' (the readings' lag corrected,
    timing.LaggedSums).

    Phi_j is built from the NEXT step's sums, scaled to this step's length. Built from
    step j's own outputs it would carry the very noise w_j it is regressed on; from an
    earlier step, noise that the estimate has already absorbed. Either is an
    errors-in-variables bias that grows with the step rate (3x the bound at 100 Hz with
    step j's own data, measured). The next step's noise is independent of both, and its
    motion differs by O(step / period), which only scales the error e that Phi multiplies.
    """
    X = sums.X
    S0, T = (sums.S0[j], sums.T[j]) if own is None else own
    value = velocity_increment(S0, T, sums.duration[j], x, nominal.g_mps2, None if X is None else X[j])
    scale = np.asarray(sums.duration[j] / sums.duration[j + 1])[..., None, None]
    return value, b1_jacobian(sums.S0[j + 1] * scale, sums.T[j + 1] * scale[..., None], x, nominal,
                              None if X is None else X[j + 1] * scale[..., None, None])


def b2_linearised(c0: np.ndarray, w_reading: np.ndarray, x: Projection) -> tuple[np.ndarray, np.ndarray]:
    """V_B2 at the estimate and H2 = dV_B2/dp: (3,), (3, n_params); or their stacks for stacks of
    step ends (c0 (m, 3, 3), w_reading (m, 3))."""
    arm = x.B @ x.lever
    v = b2_velocity(c0, w_reading, x)
    h2 = np.zeros((*v.shape, _n_params(x)))
    h2[..., I_DPSI], h2[..., I_DTHETA] = _stand_columns(v, x)
    h2[..., I_DLAMBDA2] = apply(c0, cross3(w_reading, cross3(_EX, arm))) @ x.A.T
    h2[..., SL_DR] = x.A @ c0 @ skew(w_reading) @ x.B
    return v, h2
