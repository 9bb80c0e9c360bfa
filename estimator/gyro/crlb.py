"""The Cramér–Rao bound of the gyro's parameters for a planned run (METHOD.md section 11).

The gyro model G = diag(Kg) (Mg omega + Gs f) + B + noise is linear in its parameters given the
rate and f, so its Fisher information is sum_t G_t^T Sigma^-1 G_t with G_t = dG(t)/dtheta at the
truth, Sigma = diag(noise Kg)^2. Besides the 21 gyro parameters (results.flat's names, their units)
theta holds what the reference rate is taken with and the accelerometers estimate: the angle
sensor's zero dlambda2 (arcmin) and the two clocks' offset (ms) and drift (ppm), through

    dG/d dlambda2 = diag(Kg) (Mg d omega/d lambda2 + Gs d f/d lambda2),   dG/dL = diag(Kg) Mg omega',  dG/dd = -t dG/dL.

Their prior information is the accelerometers' own bound for the same plan (estimator/crlb.py's
Fisher matrix, marginalised over its other parameters): the gyro's data add to it, so the bound
is that of one estimator of both triads; the dynamic gyro method, which takes the filter's
values, reaches it where the gyro's data add little (docs/gyro.md measures how close).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..crlb import CramerRaoBound, bound_from_fisher
from ..model import ARCMIN, gravity_in_platter, kinematic_acceleration, platter_acceleration, platter_rate
from ..simulate import SimulationConfig, VirtualRig
from .model import earth_rate_dps
from .rate_table import OFF_DIAGONAL
from .results import flat
from .simulate import GyroSimulation, true_rate_dps

NUISANCE_NAMES = ("delta_lambda2", "offset_ms", "drift_ppm")
# The accelerometer bound's units for these (SI) into the names' (arcmin, ms, ppm).
_ACCEL_NAMES_SCALE = {"delta_lambda2": 1 / ARCMIN, "offset_ms": 1e3, "drift_ppm": 1e6}
_BLOCK = 20000   # samples per block of the sum (bounds memory for long runs)



@dataclass(frozen=True)
class GyroBound:
    """1-sigma bounds of the gyro's parameters (results.flat's names and units); None where the plan
    cannot observe one. fisher: the whole information, indexed like `names` (the gyro's, then
    NUISANCE_NAMES)."""

    names: tuple[str, ...]
    sigma: dict[str, float | None]
    fisher: np.ndarray


def output_jacobian(config: SimulationConfig, gyro: GyroSimulation, t: np.ndarray) -> np.ndarray:
    """dG/dtheta at the rows stamped t, (n, 3, 24): the gyro's 21 parameters, then NUISANCE_NAMES."""
    truth = gyro.truth
    assert truth.Gs is not None   # a bound is for the model with Gs
    motion = config.trajectory.evaluate(config.imperfections.true_time_of_sample(t))
    l2 = motion.angle[:, 1] + config.truth.stand.dlambda2
    r1, r2 = motion.rate[:, 0], motion.rate[:, 1]
    omega = true_rate_dps(config, t, gyro.site)
    f = VirtualRig(config, None).specific_force(t)
    n, kg, mg = len(t), truth.Kg, truth.Mg
    cols = np.zeros((n, 3, 24))
    sensed = omega @ mg.T + f @ truth.Gs.T
    for i in range(3):
        cols[:, i, i] = sensed[:, i]                          # Kg_i
        cols[:, i, 3 + i] = 1.0                               # B_i
        cols[:, i, 12 + 3 * i:15 + 3 * i] = kg[i] * f         # Gs_i.
    angle_names = list(flat(truth))[6:12]
    for (i, j), (name, sign) in OFF_DIAGONAL.items():
        cols[:, i, 6 + angle_names.index(name)] = kg[i] * sign * ARCMIN * omega[:, j]
    zero = np.zeros(n)
    l1 = motion.angle[:, 0] + config.truth.stand.dlambda1
    stand, h = config.truth.stand, 1e-6
    w = platter_rate(l2, r1, r2)
    earth = omega - np.degrees(w)
    # lambda2 turns the platter's rate, Earth's rate and f in frame 2
    d_omega_dl2 = np.degrees(np.stack([zero, -np.sin(l2) * r1, -np.cos(l2) * r1], axis=1)) + (
        earth_rate_dps(gyro.site, l1, l2 + h, stand.dpsi, stand.dtheta)
        - earth_rate_dps(gyro.site, l1, l2 - h, stand.dpsi, stand.dtheta)) / (2 * h)

    def force(lambda2: np.ndarray) -> np.ndarray:
        kinematic = kinematic_acceleration(config.lever_arm_m, platter_rate(lambda2, r1, r2), platter_acceleration(
            lambda2, r1, r2, motion.acc[:, 0], motion.acc[:, 1]))
        f: np.ndarray = gravity_in_platter(l1, lambda2, stand.dpsi, stand.dtheta) + kinematic / config.g
        return f

    d_up_dl2 = (force(l2 + h) - force(l2 - h)) / (2 * h)
    cols[:, :, 21] = (d_omega_dl2 @ mg.T + d_up_dl2 @ truth.Gs.T) * kg * ARCMIN
    # d omega/dt along the motion: the platter's acceleration and Earth's rate turning in frame 2
    omega_dot = np.degrees(platter_acceleration(l2, r1, r2, motion.acc[:, 0], motion.acc[:, 1])) + np.cross(earth, w)
    per_lag = (omega_dot @ mg.T) * kg                        # dG/dL, output units per s
    cols[:, :, 22] = per_lag * 1e-3
    cols[:, :, 23] = -t[:, None] * per_lag * 1e-6
    return cols


def accelerometer_prior(accel: CramerRaoBound) -> np.ndarray:
    """The accelerometers' information on NUISANCE_NAMES (arcmin, ms, ppm), marginalised over their
    other parameters; zero where their plan does not observe one (no level reading: dlambda2)."""
    keep = [k for k, name in enumerate(accel.names) if name not in accel.unobservable]
    cov = np.linalg.inv(accel.fisher[np.ix_(keep, keep)])
    kept = [accel.names[k] for k in keep]
    observed = [name for name in NUISANCE_NAMES if name in kept]
    idx = [kept.index(name) for name in observed]
    scale = np.array([_ACCEL_NAMES_SCALE[name] for name in observed])
    info = np.linalg.inv(cov[np.ix_(idx, idx)] * np.outer(scale, scale))
    prior = np.zeros((len(NUISANCE_NAMES), len(NUISANCE_NAMES)))
    at = [NUISANCE_NAMES.index(name) for name in observed]
    prior[np.ix_(at, at)] = info
    return prior


def gyro_cramer_rao(config: SimulationConfig, gyro: GyroSimulation, accel: CramerRaoBound | None) -> GyroBound:
    """The bound of every gyro parameter for the configuration's plan, rate and the gyro's noise.

    accel: the accelerometers' bound for the same configuration (estimator/crlb.py's cramer_rao),
    whose information on dlambda2 and the clocks is the prior on them; None: they are known.
    """
    if gyro.noise_dps <= 0:
        raise ValueError("the gyro's noise must be positive for a finite Fisher information")
    sigma_out = gyro.noise_dps * gyro.truth.Kg
    t_all = config.sample_times()
    p = 24
    J = np.zeros((p, p))
    for start in range(0, len(t_all), _BLOCK):
        G = output_jacobian(config, gyro, t_all[start:start + _BLOCK]) / sigma_out[None, :, None]
        J += np.einsum("nip,niq->pq", G, G, optimize=True)
    names = (*flat(gyro.truth), *NUISANCE_NAMES)
    if accel is None:
        sigma, _ = bound_from_fisher(J[:21, :21], names[:21])
    else:
        J[21:, 21:] += accelerometer_prior(accel)
        sigma, _ = bound_from_fisher(J, names)
    return GyroBound(names[:21], {name: sigma[name] for name in names[:21]}, J)
