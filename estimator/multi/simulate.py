"""A simulated session: N modules on one virtual stand, one motion, one set of angle readings.

Each module has its own random errors (the seed's Table 3 sigmas), its own lever-arm
error and its own nominal position on the platter; the stand's errors, the motion, the
angle readings and the level reading are the stand's, shared by all.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..atomic import Named, check_outputs
from ..model import StandErrors
from ..results import CalibrationResult
from ..runfile import RunData
from ..simulate import SimulationConfig, Truth, VirtualRig, random_triad
from ..trajectory import peak_rate_and_acceleration
from .fixture import Fixture, serial_file_stem
from .session import session_outputs, write_session

# Lever-arm errors drawn per module (1-sigma per axis), as the random-dynamic preset draws them.
DELTA_R_SIGMA_M = 10e-3


@dataclass(frozen=True)
class SimulatedSession:
    runs: dict[str, RunData]
    truths: dict[str, CalibrationResult]
    configs: dict[str, SimulationConfig]
    stand: StandErrors


def evenly(base: SimulationConfig, modules: int) -> Fixture:
    """`modules` modules evenly round the platter, the first at base's nominal lever arm."""
    if modules < 1:
        raise ValueError(f"a session needs at least one module, got {modules}")
    x, y, z = (1e3 * r for r in base.R_nominal_m)
    return Fixture.evenly(modules, (x, y, z))


def module_configs(base: SimulationConfig, fixture: Fixture, rng: np.random.Generator) -> dict[str, SimulationConfig]:
    """base's stand, motion and imperfections; per module of the fixture its position, a random
    triad and a random lever-arm error."""
    configs = {}
    for serial, R_mm in zip(fixture.serials, fixture.R_nominal_mm):
        truth = Truth(random_triad(rng, base.K_nominal, base.W0_nominal), base.truth.stand,
                      rng.normal(0.0, DELTA_R_SIGMA_M, 3))
        x, y, z = (r / 1e3 for r in R_mm)
        configs[serial] = replace(base, truth=truth, R_nominal_m=(x, y, z))
    return configs


def simulate_session(base: SimulationConfig, fixture: Fixture, rng: np.random.Generator) -> SimulatedSession:
    configs = module_configs(base, fixture, rng)
    modules = len(fixture)
    stand_rig = VirtualRig(base, rng)
    level = stand_rig.level_reading() if base.with_level_check else None
    t = base.sample_times()
    readings = stand_rig.angle_readings(t)
    peak_rate, peak_acc = peak_rate_and_acceleration(base.trajectory)
    runs, truths = {}, {}
    for k, (serial, config) in enumerate(configs.items()):
        extra = {"simulated": {"peak_rate_deg_s": float(np.degrees(peak_rate)),
                               "peak_acceleration_deg_s2": float(np.degrees(peak_acc)),
                               "noise_mg": config.imperfections.noise_mg, "sample_rate_hz": config.sample_rate_hz,
                               "module": k + 1, "modules": modules}}
        rig = VirtualRig(config, rng)
        runs[serial] = RunData(t, readings, rig.outputs(t), rig.meta(level, extra))
        truths[serial] = config.truth.as_result(runs[serial].duration_s, len(t))
    return SimulatedSession(runs, truths, configs, base.truth.stand)


def write_simulated_session(folder: Path, base: SimulationConfig, fixture: Fixture, rng: np.random.Generator,
                            what: str, inputs: Iterable[Named] = ()) -> SimulatedSession:
    """A simulated session written as a session folder with each module's truth in folder/truth/;
    every output is checked first against `inputs` (`what` names the folder's option in the messages)."""
    truths = [(what, _truth_path(folder, serial)) for serial in fixture.serials]
    check_outputs([*session_outputs(folder, fixture.serials, what), *truths], inputs, folders=[(what, folder)])
    session = simulate_session(base, fixture, rng)
    write_session(folder, session.runs)
    for serial, truth in session.truths.items():
        truth.save(_truth_path(folder, serial))
    return session


def _truth_path(folder: Path, serial: str) -> Path:
    return folder / "truth" / f"{serial_file_stem(serial)}.json"
