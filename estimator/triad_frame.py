"""Frame-independent views of a triad's sensitive axes, and the scalar method's frame convention.

A rotation of the triad's frame changes M but not the axes' sensitivities |row i of
diag(K) M| nor the angles between the axes; these are what results from methods with
different frame conventions (or from other tools) can be compared on.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .model import ARCMIN, MISALIGNMENT_NAMES, misalignment_matrix
from .results import ParameterSet

PAIRS = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def parameter_set(K: Iterable[Any], W0: Iterable[Any], angles: Mapping[str, float | None]) -> ParameterSet:
    """K, W0 and the named angles (arcmin); angles not given are null, as is a null W0."""
    return ParameterSet(tuple(float(k) for k in K), tuple(None if w is None else float(w) for w in W0),
                        {n: angles.get(n) for n in MISALIGNMENT_NAMES})


def sensitivity_matrix(values: ParameterSet) -> np.ndarray:
    """A = diag(K) M, with angles a result leaves null taken as zero."""
    angles = {n: (values.misalignment_arcmin.get(n) or 0.0) * ARCMIN for n in MISALIGNMENT_NAMES}
    a: np.ndarray = np.asarray(values.K_mV_per_g, float)[:, None] * misalignment_matrix(angles)
    return a


def to_scalar_convention(values: ParameterSet) -> ParameterSet:
    """What the scalar method observes of a full parameter set: A rotated to lower-triangular form.

    A = L Q^T (an LQ decomposition, from QR of A^T); L = diag(K') M' in the scalar convention.
    """
    _, R = np.linalg.qr(sensitivity_matrix(values).T)
    L = R.T * np.sign(np.diag(R))  # positive diagonal
    K = np.diag(L).copy()
    M = L / K[:, None]
    return parameter_set(K, values.W0_mV, {"alpha_x": M[1, 0] / ARCMIN, "beta_x": -M[2, 0] / ARCMIN,
                                            "gamma_y": M[2, 1] / ARCMIN})


def axis_sensitivities(values: ParameterSet) -> np.ndarray:
    """|row i of A|: output per g along each sensitive axis, the same in every frame."""
    norms: np.ndarray = np.linalg.norm(sensitivity_matrix(values), axis=1)
    return norms


def inter_axis_angles_arcmin(values: ParameterSet) -> dict[str, float]:
    """90 deg minus the angle between each pair of sensitive axes (positive: closer than 90 deg)."""
    A = sensitivity_matrix(values)
    n = A / np.linalg.norm(A, axis=1)[:, None]
    return {pair: float((np.pi / 2 - np.arccos(np.clip(n[i] @ n[j], -1, 1))) / ARCMIN)
            for pair, (i, j) in PAIRS.items()}
