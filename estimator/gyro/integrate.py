"""The rotation a gyro's rates describe between two samples: imu_tk's RK4 on the quaternion.

imu_tk (integration.h, quatIntegrationStepRK4) steps q' = 1/2 Omega(omega) q from sample i to
i+1 with omega_i, their mean, and omega_(i+1), normalising after every step. The step is linear
in q, so each is a 4x4 matrix; their product, normalised once, is the same rotation (a
normalisation only scales), and the product is taken pairwise over all segments at once, so a
whole recording costs a few vectorised matrix products instead of a Python loop per sample.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

IDENTITY4 = np.eye(4)
StepMatrices = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]   # (omega0, omega1, dt) -> (n, 4, 4)


def half_omega(omega: np.ndarray) -> np.ndarray:
    """1/2 Omega(omega), (n, 4, 4): q' = q (x) (0, omega), omega in the body frame (imu_tk's skew)."""
    x, y, z = omega[:, 0], omega[:, 1], omega[:, 2]
    zero = np.zeros_like(x)
    rows = [[zero, -x, -y, -z], [x, zero, z, -y], [y, -z, zero, x], [z, y, -x, zero]]
    half: np.ndarray = 0.5 * np.moveaxis(np.array(rows), (0, 1), (-2, -1))
    return half


def rk4_steps(omega0: np.ndarray, omega1: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """The RK4 step matrices Phi (n, 4, 4), q_next = Phi q, for rates omega0 -> omega1 over dt."""
    a0, am, a1 = half_omega(omega0), half_omega(0.5 * (omega0 + omega1)), half_omega(omega1)
    h = dt[:, None, None]
    k1 = a0
    k2 = am @ (IDENTITY4 + 0.5 * h * k1)
    k3 = am @ (IDENTITY4 + 0.5 * h * k2)
    k4 = a1 @ (IDENTITY4 + h * k3)
    phi: np.ndarray = IDENTITY4 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return phi


def _ordered_product(steps: np.ndarray) -> np.ndarray:
    """steps (k, L, 4, 4) -> (k, 4, 4): step L-1 @ ... @ step 0, pairwise."""
    while steps.shape[1] > 1:
        if steps.shape[1] % 2:
            pad = np.broadcast_to(IDENTITY4, (steps.shape[0], 1, 4, 4))
            steps = np.concatenate([steps, pad], axis=1)
        steps = steps[:, 1::2] @ steps[:, 0::2]
    return steps[:, 0]


def quaternion_to_rotation(q: np.ndarray) -> npt.NDArray[np.float64]:
    """(k, 4) unit quaternions (w, x, y, z) -> (k, 3, 3), as ceres::QuaternionToRotation."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    rows = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def segment_rotations(t: np.ndarray, omega_rad_s: np.ndarray, segments: list[tuple[int, int]],
                      steps: StepMatrices = rk4_steps) -> np.ndarray:
    """For each (first, last) sample pair, the rotation R (k, 3, 3) from the body at `last` to the body
    at `first`, integrating the rates of samples first..last (imu_tk: last - first RK4 steps; `steps`
    another scheme). A vector fixed in space, v_first in the first body frame, is R^T v_first in the last."""
    lengths = [last - first for first, last in segments]
    if not segments or min(lengths) < 1:
        raise ValueError("every segment needs at least two samples")
    padded = np.broadcast_to(IDENTITY4, (len(segments), max(lengths), 4, 4)).copy()
    index = np.concatenate([np.arange(first, last) for first, last in segments])
    matrices = steps(omega_rad_s[index], omega_rad_s[index + 1], t[index + 1] - t[index])
    offsets = np.cumsum([0, *lengths])
    for k, n in enumerate(lengths):
        padded[k, :n] = matrices[offsets[k]:offsets[k + 1]]
    q = _ordered_product(padded)[:, :, 0]
    return quaternion_to_rotation(q / np.linalg.norm(q, axis=1)[:, None])
