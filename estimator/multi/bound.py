"""The Cramér–Rao bound of a session: N modules on one stand, the stand's errors shared.

The joint Fisher matrix over (s, theta_1..theta_N) is each module's J_i placed on the
shared s and its own theta_i, plus the level reading once. Module i's bound in it is that
of its own (s, theta_i) with every other module's information on s added: the Schur
complement J_j[s,s] - J_j[s,th] J_j[th,th]^-1 J_j[th,s] of each j != i (what module j tells
of s once its own parameters are eliminated). So each module's bound is one
`bound_in_report_units` of an 18 x 18 matrix, with its names, units and unobservable
parameters as for one module; the stand's block is the same in all of them.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..crlb import STAND_NAMES, CramerRaoBound, bound_in_report_units, fisher_information, level_information
from ..crlb import parameter_names as bound_names
from ..simulate import SimulationConfig


def _stand_information(J: np.ndarray, stand: list[int], own: list[int]) -> np.ndarray:
    """What one module's data say of the stand once its own parameters are eliminated."""
    cross = J[np.ix_(stand, own)]
    information: np.ndarray = J[np.ix_(stand, stand)] - cross @ np.linalg.pinv(J[np.ix_(own, own)]) @ cross.T
    return information


def module_fishers(configs: Sequence[SimulationConfig], include_nonlinearity: bool = False,
                   sum_rate_hz: float | None = None) -> list[np.ndarray]:
    """Each module's Fisher matrix of its own data (no level reading: that is the stand's, added once).

    sum_rate_hz: sum over samples at this lower rate and scale to the run's (for smooth motion
    the bound then differs by < 0.05 % at 100 Hz for 1 kHz, docs/planning.md section 3)."""
    fishers = []
    for c in configs:
        rate = c.sample_rate_hz if sum_rate_hz is None else min(sum_rate_hz, c.sample_rate_hz)
        J = fisher_information(replace(c, sample_rate_hz=rate), level_sigma_arcmin=None,
                               include_nonlinearity=include_nonlinearity)
        fishers.append(J * (c.sample_rate_hz / rate))
    return fishers


def session_bounds(configs: Sequence[SimulationConfig], *, level_sigma_arcmin: float | None = 0.5,
                   include_nonlinearity: bool = False, fishers: Sequence[np.ndarray] | None = None,
                   ) -> list[CramerRaoBound]:
    """Each module's bound in the joint estimate, in the order of `configs` (one stand, one motion);
    `fishers`: module_fishers(configs) when already computed."""
    if not configs:
        raise ValueError("a session needs at least one module")
    names = bound_names(include_nonlinearity)
    stand = [names.index(n) for n in STAND_NAMES]
    own = [i for i in range(len(names)) if i not in stand]
    fishers = module_fishers(configs, include_nonlinearity) if fishers is None else fishers
    shares = [_stand_information(J, stand, own) for J in fishers]
    level = (level_information(names, level_sigma_arcmin)[np.ix_(stand, stand)]
             if level_sigma_arcmin is not None and configs[0].with_level_check else 0.0)
    total = sum(shares, start=np.zeros((3, 3)))
    t = configs[0].sample_times()
    bounds = []
    for config, J, share in zip(configs, fishers, shares):
        joint = J.copy()
        joint[np.ix_(stand, stand)] += total - share + level
        bounds.append(bound_in_report_units(joint, names, tuple(config.K_nominal),
                                            float(len(t) / config.sample_rate_hz), len(t)))
    return bounds


def bounds_as_added(configs: Sequence[SimulationConfig], *, level_sigma_arcmin: float | None = 0.5,
                    include_nonlinearity: bool = False, sum_rate_hz: float | None = None) -> list[list[CramerRaoBound]]:
    """session_bounds with the first 1, 2, ..., N of the fixture's modules on the platter."""
    fishers = module_fishers(configs, include_nonlinearity, sum_rate_hz)
    return [session_bounds(configs[:n], level_sigma_arcmin=level_sigma_arcmin,
                           include_nonlinearity=include_nonlinearity, fishers=fishers[:n])
            for n in range(1, len(configs) + 1)]
