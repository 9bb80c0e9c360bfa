"""The rotation a gyro's rates describe between two samples: imu_tk's RK4 on the quaternion.

imu_tk (integration.h, quatIntegrationStepRK4) steps q' = 1/2 q (x) (0, omega) from sample i to
i+1 with omega_i, their mean, and omega_(i+1), normalising after every step. The step is linear
in q and every term is a right product, so one step is q_next = q (x) p with a step quaternion p;
the steps' product, normalised once, is the same rotation (a normalisation only scales), taken
pairwise over all segments at once: a recording costs a few vectorised products, not a loop.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

ONE = np.array([1.0, 0.0, 0.0, 0.0])
StepQuaternions = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]   # (omega0, omega1, dt) -> (n, 4)


def hamilton(a: np.ndarray, b: np.ndarray) -> npt.NDArray[np.float64]:
    """a (x) b for quaternions (w, x, y, z) along the last axis."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def _pure(omega: np.ndarray) -> np.ndarray:
    """1/2 (0, omega): the quaternion q' = q (x) it, omega in the body frame (imu_tk's skew matrix)."""
    return np.concatenate([np.zeros((len(omega), 1)), 0.5 * omega], axis=1)


def rk4_steps(omega0: np.ndarray, omega1: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """imu_tk's RK4 step as a quaternion p (n, 4), q_next = q (x) p, for rates omega0 -> omega1 over dt."""
    a0, am, a1 = _pure(omega0), _pure(0.5 * (omega0 + omega1)), _pure(omega1)
    h = dt[:, None]
    k1 = a0
    k2 = hamilton(ONE + 0.5 * h * k1, am)
    k3 = hamilton(ONE + 0.5 * h * k2, am)
    k4 = hamilton(ONE + h * k3, a1)
    step: np.ndarray = ONE + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return step


def _ordered_product(steps: np.ndarray) -> np.ndarray:
    """steps (k, L, 4) -> (k, 4): step 0 (x) step 1 (x) ... (x) step L-1, pairwise."""
    while steps.shape[1] > 1:
        if steps.shape[1] % 2:
            steps = np.concatenate([steps, np.broadcast_to(ONE, (steps.shape[0], 1, 4))], axis=1)
        steps = hamilton(steps[:, 0::2], steps[:, 1::2])
    return steps[:, 0]


def quaternion_to_rotation(q: np.ndarray) -> npt.NDArray[np.float64]:
    """(k, 4) unit quaternions (w, x, y, z) -> (k, 3, 3), as ceres::QuaternionToRotation."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    rows = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def segment_rotations(t: np.ndarray, omega_rad_s: np.ndarray, segments: list[tuple[int, int]],
                      steps: StepQuaternions = rk4_steps) -> np.ndarray:
    """For each (first, last) sample pair, the rotation R (k, 3, 3) from the body at `last` to the body
    at `first`, integrating the rates of samples first..last (imu_tk: last - first RK4 steps; `steps`
    another scheme). A vector fixed in space, v_first in the first body frame, is R^T v_first in the last."""
    lengths = [last - first for first, last in segments]
    if not segments or min(lengths) < 1:
        raise ValueError("every segment needs at least two samples")
    padded = np.broadcast_to(ONE, (len(segments), max(lengths), 4)).copy()
    index = np.concatenate([np.arange(first, last) for first, last in segments])
    quaternions = steps(omega_rad_s[index], omega_rad_s[index + 1], t[index + 1] - t[index])
    offsets = np.cumsum([0, *lengths])
    for k, n in enumerate(lengths):
        padded[k, :n] = quaternions[offsets[k]:offsets[k + 1]]
    q = _ordered_product(padded)
    return quaternion_to_rotation(q / np.linalg.norm(q, axis=1)[:, None])
