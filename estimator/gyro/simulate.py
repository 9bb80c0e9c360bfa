"""A virtual gyro triad beside the virtual accelerometers: the same stand, trajectory and clock.

The accelerometer run comes from estimator/simulate.py unchanged (its samples are the same to
the bit with or without a gyro: the gyro draws its noise after the whole accelerometer run).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model import MISALIGNMENT_NAMES, platter_rate
from ..simulate import SimulatedRun, SimulationConfig, VirtualRig, simulate
from .model import GyroParams, Site, earth_rate_dps, gyro_outputs
from .runfile import GyroRun, GyroSpec

# A MEMS gyro's spreads about its datasheet (issue 27): scale 0.3 %, bias 0.5 deg/s, angles 30', Gs 0.05 (deg/s)/g.
MEMS_SPREAD = {"Kg_percent": 0.3, "B_dps": 0.5, "angle_arcmin": 30.0, "Gs_dps_per_g": 0.05}
DEFAULT_GYRO_SPEC = GyroSpec(Kg_nominal_per_dps=(10.0, 10.0, 10.0), B_nominal=(1500.0, 1500.0, 1500.0))
DEFAULT_NOISE_DPS = 0.1     # per sample at 1 kHz: a MEMS gyro's 0.005 (deg/s)/sqrt(Hz) over 500 Hz


@dataclass(frozen=True)
class GyroSimulation:
    """The virtual gyro: its truth, the datasheet its sidecar states, its noise, and the site."""

    truth: GyroParams
    spec: GyroSpec = DEFAULT_GYRO_SPEC
    noise_dps: float = DEFAULT_NOISE_DPS
    site: Site | None = None


@dataclass(frozen=True)
class SimulatedImu:
    run: GyroRun
    accel: SimulatedRun
    truth: GyroParams


def random_gyro(rng: np.random.Generator, spec: GyroSpec = DEFAULT_GYRO_SPEC,
                spread: dict[str, float] = MEMS_SPREAD) -> GyroParams:
    """A gyro drawn about its datasheet with MEMS-like spreads."""
    kg_nom = np.asarray(spec.Kg_nominal_per_dps, dtype=float)
    kg = kg_nom * (1 + rng.normal(0.0, spread["Kg_percent"] / 100, 3))
    bias = np.asarray(spec.B_nominal, dtype=float) + kg_nom * rng.normal(0.0, spread["B_dps"], 3)
    angles = dict(zip(MISALIGNMENT_NAMES, (float(a) for a in rng.normal(0.0, spread["angle_arcmin"], 6))))
    return GyroParams(Kg=kg, B=bias, angles_arcmin=angles, Gs=rng.normal(0.0, spread["Gs_dps_per_g"], (3, 3)))


def true_rate_dps(config: SimulationConfig, t: npt.ArrayLike, site: Site | None) -> np.ndarray:
    """The platter's inertial rate in the instrument frame at the samples stamped t, deg/s: the stand's
    motion (true angles: readings plus the sensors' zeros) and Earth's rate."""
    motion = config.trajectory.evaluate(config.imperfections.true_time_of_sample(t))
    stand = config.truth.stand
    lambda1 = motion.angle[:, 0] + stand.dlambda1
    lambda2 = motion.angle[:, 1] + stand.dlambda2
    relative = np.degrees(platter_rate(lambda2, motion.rate[:, 0], motion.rate[:, 1]))
    total: np.ndarray = relative + earth_rate_dps(site, lambda1, lambda2, stand.dpsi, stand.dtheta)
    return total


def gyro_samples(config: SimulationConfig, gyro: GyroSimulation, t: npt.ArrayLike,
                 rng: np.random.Generator) -> np.ndarray:
    """The gyro's outputs at the samples stamped t, (n, 3), in its output units."""
    omega = true_rate_dps(config, t, gyro.site)
    f = VirtualRig(config, None).specific_force(t)
    noise = rng.normal(0.0, gyro.noise_dps, omega.shape) * gyro.truth.Kg
    out: np.ndarray = gyro_outputs(gyro.truth, omega, f) + noise
    return out


def simulate_imu(config: SimulationConfig, gyro: GyroSimulation, rng: np.random.Generator) -> SimulatedImu:
    """The accelerometer run of estimator/simulate.py and the gyro's columns beside it."""
    accel = simulate(config, rng)
    outputs = gyro_samples(config, gyro, accel.run.t, rng)
    run = GyroRun(accel.run, outputs, gyro.spec, gyro.site)
    return SimulatedImu(run, accel, gyro.truth)

