"""Raw gyro outputs into deg/s: the inverse of METHOD.md section 11's model,
omega = Mg^-1 (diag(Kg)^-1 (G - B) - Gs f), the inertial rate (Earth's included) in the instrument frame."""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from .model import GyroParams


def corrected_rates_dps(params: GyroParams, outputs: npt.ArrayLike, f_g: npt.ArrayLike | None) -> np.ndarray:
    """(n, 3) deg/s from outputs (n, 3); f_g (n, 3), the specific force in g, takes Gs out where modelled."""
    sensed = (np.asarray(outputs, dtype=float) - params.B) / params.Kg
    if params.Gs is not None:
        if f_g is None:
            raise InputError("the gyro's g-sensitivity needs the specific force: give the accelerometers' calibration")
        sensed = sensed - np.asarray(f_g, dtype=float) @ params.Gs.T
    rates: np.ndarray = np.linalg.solve(params.Mg, sensed.T).T
    return rates
