"""The parameter vector the dynamic filter estimates, and its report units.

Internal units keep the state well scaled: angles in rad, lengths in m, biases as
dW0 / K_nom in g, scale factors as dK / K_nom (a fraction). The order is the seed's
eq. 5 without dV (which the filter keeps in front of these); the nine K_ij (1/g, the
nonlinearity of METHOD.md section 3) follow only with DynamicOptions(nonlinearity=True).
With a run that reports its temperature, the biases' thermal slopes k_T (g per degC, the
bias at the step's temperature being W0 + k_T (T - T_ref)) follow the model's parameters.
The two clocks' offset (s) and drift (a fraction; METHOD.md section 9) come last, so the
blocks see the same model vector with or without either.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..model import ARCMIN, AXES, MISALIGNMENT_NAMES, NONLINEARITY_NAMES
from ..nominal import Nominal
from ..results import THERMAL_KEYS, ParameterSet

PARAMETERS = ("delta_psi", "delta_theta_c", "delta_lambda2", "dR_x", "dR_y", "dR_z",
              "W0_x", "W0_y", "W0_z", "K_x", "K_y", "K_z") + MISALIGNMENT_NAMES
N_PARAMS = len(PARAMETERS)
I_DPSI, I_DTHETA, I_DLAMBDA2 = 0, 1, 2
SL_DR, SL_W0, SL_K, SL_ANGLES = slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 18)
SL_KIJ = slice(N_PARAMS, N_PARAMS + len(NONLINEARITY_NAMES))
THERMAL_NAMES = THERMAL_KEYS
N_THERMAL = len(THERMAL_NAMES)
TIMING_NAMES = ("offset_ms", "drift_ppm")
N_TIMING = len(TIMING_NAMES)
# Without the level reading these three are not separable from the motion alone.
LEVEL_DEPENDENT = ("delta_lambda2", "gamma_y", "gamma_z")
NOT_SEPARABLE_NOTE = ("delta_lambda2, gamma_y and gamma_z are not separable without the level reading "
                      "(meta.level_check): reported as null")

# Prior 1-sigma of the deviations from nominal, internal units: W0 30 mg (2x the seed's
# Table 3), K 1.5 % and misalignments 1.5 deg (1.5x Table 3), levelling and sensor offsets
# 0.6 deg, lever-arm error 9 mm. The data outweigh it by far (its share of the information
# is ~1 %), but it bounds how far the live filter's estimate wanders before the motion makes
# everything observable: with a prior 3x as wide its early Jacobians, taken at those
# estimates, left errors 1.5x its sigmas (measured); with this one the sigmas are honest.
# DynamicOptions.prior_scale widens it for modules or stands known to be worse.
PRIOR_SIGMA = np.array([0.6 * np.pi / 180] * 3 + [9e-3] * 3 + [0.03] * 3 + [0.015] * 3 + [1.5 * np.pi / 180] * 6)
# K_ij of MEMS accelerometers are a few 1e-3 /g at most (0.1-0.5 % of 1 g full scale): 1e-2 /g.
PRIOR_SIGMA_KIJ = np.full(len(NONLINEARITY_NAMES), 1e-2)
# The clocks: a USB link adds 1-16 ms, an MCU crystal is off by 20-100 ppm (METHOD.md 9).
# 10 ms and 100 ppm put 20 ms and 200 ppm at 2 sigma, which the filter pulls in from zero
# (docs/dynamic.md section 8); the prior bounds the lag the live filter tries early on.
PRIOR_SIGMA_TIMING = np.array([10e-3, 100e-6])
# MEMS biases move 0.1-1 mg/degC (the ADXL355 0.15, the seed's figure 1.2): 2 mg/degC.
PRIOR_SIGMA_THERMAL = np.full(N_THERMAL, 2e-3)
_EXTRA_SCALE = {**dict.fromkeys(NONLINEARITY_NAMES, 1.0), "offset_ms": 1e3, "drift_ppm": 1e6}


def model_names(nonlinearity: bool) -> tuple[str, ...]:
    """The model's parameters, which the blocks take (without the timing)."""
    return PARAMETERS + NONLINEARITY_NAMES if nonlinearity else PARAMETERS


def parameter_names(nonlinearity: bool, thermal: bool = False) -> tuple[str, ...]:
    """Everything the filter estimates: the model's parameters, k_T with a temperature, then offset and drift."""
    return model_names(nonlinearity) + (THERMAL_NAMES if thermal else ()) + TIMING_NAMES


def prior_sigma(nonlinearity: bool, thermal: bool = False) -> np.ndarray:
    model = np.concatenate([PRIOR_SIGMA, PRIOR_SIGMA_KIJ]) if nonlinearity else PRIOR_SIGMA
    return np.concatenate([model, PRIOR_SIGMA_THERMAL if thermal else [], PRIOR_SIGMA_TIMING])


def thermal_slice(names: tuple[str, ...]) -> slice | None:
    """Where k_T sits in `names`, None without it."""
    if THERMAL_NAMES[0] not in names:
        return None
    start = names.index(THERMAL_NAMES[0])
    return slice(start, start + N_THERMAL)


def report_scale(nominal: Nominal, names: tuple[str, ...] = PARAMETERS) -> np.ndarray:
    """Report unit per internal unit of each of `names` (arcmin, mm, output unit, output unit
    per g; K_ij in 1/g; k_T in output unit per degC; offset in ms, drift in ppm)."""
    scale = np.concatenate([[1 / ARCMIN] * 3, [1e3] * 3, nominal.K, nominal.K, [1 / ARCMIN] * 6])
    thermal = {n: float(k) for n, k in zip(THERMAL_NAMES, nominal.K)}
    return np.concatenate([scale, [thermal[n] if n in thermal else _EXTRA_SCALE[n] for n in names[N_PARAMS:]]])


def report_offset(nominal: Nominal, names: tuple[str, ...] = PARAMETERS) -> np.ndarray:
    return np.concatenate([np.zeros(6), nominal.W0, nominal.K, np.zeros(6), np.zeros(len(names) - N_PARAMS)])


def parameter_set(flat: Mapping[str, float | None]) -> ParameterSet:
    nonlinearity = (tuple(tuple(flat[f"K_{a}{b}"] for b in AXES) for a in AXES)
                    if NONLINEARITY_NAMES[0] in flat else None)
    return ParameterSet(
        K_mV_per_g=tuple(flat[f"K_{a}"] for a in AXES),
        W0_mV=tuple(flat[f"W0_{a}"] for a in AXES),
        misalignment_arcmin={n: flat[n] for n in MISALIGNMENT_NAMES},
        nonlinearity_per_g=nonlinearity,
        stand={f"{k}_arcmin": flat[k] for k in ("delta_psi", "delta_theta_c", "delta_lambda2")},
        delta_R_mm=tuple(flat[f"dR_{a}"] for a in AXES),
        timing={n: flat[n] for n in TIMING_NAMES} if TIMING_NAMES[0] in flat else None,
        thermal={n: flat[n] for n in THERMAL_NAMES} if THERMAL_NAMES[0] in flat else None,
    )
