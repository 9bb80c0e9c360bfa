"""The seed's optimal Kalman filter (OFK of Fig. 4) on filterpy, closed or open loop.

Closed loop (the live filter): after every update the estimated errors are fed back:
the parameter estimate absorbs e_hat, B1's velocity absorbs dV_hat, and the error state
is reset to zero (the covariance is kept: the reset's Jacobian is the identity). The
linearisation point follows the estimate.

Open loop (the refinement pass): the blocks stay at a fixed reference p_ref, the error
state accumulates, and the estimate is p_ref - e_hat. With p_ref close to the truth the
error equations are linear to second order, so the pass is one Gauss-Newton step of the
whole run, free of the live filter's early linearisation errors (made while its estimate
is still far from the truth and its Jacobians are taken there).

Every predict and update goes through filterpy's KalmanFilter, the level reading's 1-D
update too (its own H and R given per call, as the velocity update's are): one update path,
filterpy's Joseph form. What the filter does not model is left to this class: the start
covariance (B1's velocity set to B2's correlates dV with the parameter errors) and the
closed loop's feed-back, which moves the error state into the estimate and zeroes it.
Routing the level update through filterpy costs nothing (it runs once a run), so the
filter keeps the library the project names for it instead of a hand-written second path.
"""
from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

from .blocks import inverse3
from .layout import I_DLAMBDA2, I_DPSI


class ErrorStateFilter:
    def __init__(self, p0: np.ndarray, prior_sigma: np.ndarray, closed_loop: bool = True):
        self.p = np.array(p0, dtype=float)           # where the blocks are evaluated
        self.prior_sigma = np.asarray(prior_sigma, dtype=float)
        n_state = 3 + len(self.p)                    # [dV, parameter errors]
        self.closed_loop = closed_loop
        self.kf = KalmanFilter(dim_x=n_state, dim_z=3)
        self.kf.inv = _inverse
        # Reused every step: only Phi, H2, q_v and r_v change.
        self._F = np.eye(n_state)
        self._H = np.zeros((3, n_state))
        self._H[:, :3] = np.eye(3)
        self._Q = np.zeros((n_state, n_state))
        self._R = np.eye(3)

    def start(self, h2: np.ndarray, r_v: float) -> None:
        """Covariance at the first step, where B1's velocity is set to B2's: dV = -H2 e + v."""
        n_state = len(self._F)
        pe = np.diag(self.prior_sigma**2)
        P = np.zeros((n_state, n_state))
        P[3:, 3:] = pe
        P[:3, :3] = h2 @ pe @ h2.T + r_v * np.eye(3)
        P[:3, 3:] = -h2 @ pe
        P[3:, :3] = P[:3, 3:].T
        self.kf.P = P
        self.kf.x = np.zeros((n_state, 1))

    def level_update(self, measured_rad: float, sigma_rad: float) -> np.ndarray:
        """The extra step z = dpsi - dlambda2 (the error (dpsi_hat - dlambda2_hat) - z is e_dpsi - e_dlambda2).

        Returns the velocity correction for B1 to absorb, as `step` does."""
        h = np.zeros((1, len(self._F)))
        h[0, 3 + I_DPSI], h[0, 3 + I_DLAMBDA2] = 1.0, -1.0
        z = (self.p[I_DPSI] - self.p[I_DLAMBDA2]) - measured_rad
        self.kf.update(np.array([[z]]), R=np.array([[sigma_rad**2]]), H=h)
        return self._feed_back()

    def step(self, phi: np.ndarray, q_v: float, z_v: np.ndarray, h2: np.ndarray, r_v: float) -> np.ndarray:
        """Predict over one step and update with z_V; returns the velocity correction for B1."""
        kf = self.kf
        self._F[:3, 3:] = phi                       # F = [[I, Phi], [0, I]] (errormodel)
        self._H[:, 3:] = -h2                        # H = [I, -H2]
        self._Q[0, 0] = self._Q[1, 1] = self._Q[2, 2] = q_v
        self._R[0, 0] = self._R[1, 1] = self._R[2, 2] = r_v
        kf.predict(F=self._F, Q=self._Q)
        kf.update(z_v.reshape(3, 1), R=self._R, H=self._H)
        return self._feed_back()

    def _feed_back(self) -> np.ndarray:
        if not self.closed_loop:
            return np.zeros(3)
        kf = self.kf
        dv: np.ndarray = kf.x[:3, 0].copy()
        self.p -= kf.x[3:, 0]
        kf.x[:] = 0.0
        return dv

    @property
    def estimate(self) -> np.ndarray:
        """The parameter estimate, internal units."""
        p: np.ndarray = np.asarray(self.p - self.kf.x[3:, 0])
        return p

    @property
    def sigma(self) -> np.ndarray:
        """1-sigma of the parameter estimates, internal units."""
        return np.asarray(np.sqrt(np.diag(self.kf.P)[3:]))

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of the parameter estimates (a copy), internal units, in the parameters' order."""
        return np.array(self.kf.P[3:, 3:])

    @property
    def innovation_nis(self) -> float:
        """The last update's normalised innovation squared y^T S^-1 y: about its dimension (3 for z_V)
        when the filter's noise model holds."""
        y = self.kf.y
        return float((y.T @ self.kf.SI @ y)[0, 0])


def _inverse(s: np.ndarray) -> np.ndarray:
    """S^-1 of an update: the velocity update's 3x3 in closed form, the level reading's 1x1 by numpy."""
    return inverse3(s) if s.shape == (3, 3) else np.asarray(np.linalg.inv(s))
