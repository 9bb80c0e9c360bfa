"""The shortest dynamic test for a required accuracy, designed from the Cramér–Rao bound.

A requirement such as "W0=0.6mg,K=0.012%,angles=4arcmin,dR=3.5mm" at a coverage factor k
is met when k times the bound of every parameter it names is within its limit: the
results' pass rule U = k u (METHOD.md section 10) with the bound as u. For a
motion shape (seed eq. 9: A1, T1, A2, T2, the smooth-start ramp and the still time)
the oscillation time enters only as the end of the run: the Fisher information grows
with it sample by sample, so one pass over the longest allowed run gives the bound at
every shorter end time, and the shortest time that meets the requirement is found by
bisection (the bound only shrinks as samples are added). The shapes are searched by
differential evolution within the stand's peak rate, peak acceleration and angle ranges.
A plan found is written as a trajectory file (estimator/trajectory_file.py).
"""
from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Generic, TypeVar, cast

import numpy as np
from scipy.optimize import differential_evolution

from .crlb import (
    STAND_NAMES,
    CramerRaoBound,
    bound_in_report_units,
    cramer_rao,
    level_information,
    output_jacobian,
    parameter_names,
)
from .errors import InputError
from .limits import StandLimits
from .model import AXES, MISALIGNMENT_NAMES
from .plan_families import Family, Law, families, starts_moving_s, with_motion_s
from .simulate import SimulationConfig
from .trajectory import HarmonicLaw, Trajectory

L = TypeVar("L", bound=Law)

# Requirement groups: a name in a requirement string -> the flat parameter names.
GROUPS = {
    "W0": tuple(f"W0_{a}" for a in AXES),
    "K": tuple(f"K_{a}" for a in AXES),
    "angles": MISALIGNMENT_NAMES,
    "stand": STAND_NAMES,
    "dR": tuple(f"dR_{a}" for a in AXES),
}
# Accepted units -> (the bound's deviation unit, factor to it).
UNITS = {"mg": ("mg", 1.0), "%": ("%", 1.0), "ppm": ("%", 1e-4), "arcmin": ("arcmin", 1.0),
         "arcsec": ("arcmin", 1 / 60), "deg": ("arcmin", 60.0), "mm": ("mm", 1.0)}


class PlanError(InputError):
    """A requirement, limit or trajectory that cannot be used; the message names it."""


class PlanCancelled(Exception):
    """The search stopped because its caller asked it to: not a fault of the input."""


@dataclass(frozen=True)
class Requirement:
    label: str               # as the user wrote it, e.g. "W0"
    names: tuple[str, ...]   # the flat parameter names it covers
    limit: float             # in the deviation unit (mg, %, arcmin, mm)
    unit: str


def parse_requirements(text: str) -> list[Requirement]:
    """"W0=0.6mg,K=0.012%,angles=4arcmin,dR=3.5mm" (a group or a single flat name each)."""
    out = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        key, sep, value = item.partition("=")
        m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([a-z%]+)\s*", value)
        if not sep or not m:
            raise PlanError(f"requirement {item!r}: expected NAME=VALUEUNIT items separated by commas, NAME one of "
                            f"{', '.join(GROUPS)} or a parameter name, UNIT one of {', '.join(UNITS)}; "
                            "e.g. W0=0.6mg,angles=4arcmin")
        key = key.strip()
        names = GROUPS.get(key) or ((key,) if key in parameter_names(True) else None)
        if names is None:
            raise PlanError(f"requirement {item!r}: unknown name {key!r}; use {', '.join(GROUPS)} or a parameter name")
        if m.group(2) not in UNITS:
            raise PlanError(f"requirement {item!r}: unknown unit {m.group(2)!r}; use {', '.join(UNITS)}")
        unit, factor = UNITS[m.group(2)]
        expected = CramerRaoBound.deviation_unit(names[0])
        if unit != expected:
            raise PlanError(f"requirement {item!r}: {key} is given in {expected}, not {m.group(2)}")
        limit = float(m.group(1)) * factor
        if limit <= 0:
            raise PlanError(f"requirement {item!r}: the limit must be positive")
        out.append(Requirement(key, names, limit, unit))
    if not out:
        raise PlanError("no requirement given; e.g. W0=0.6mg,angles=4arcmin")
    return out


def requirement_ratios(bound: CramerRaoBound, requirements: list[Requirement],
                       coverage_k: float) -> dict[str, float]:
    """coverage_k x bound / limit per parameter named (inf where unobservable); <= 1 is met."""
    ratios = {}
    for req in requirements:
        for name in req.names:
            s = bound.deviation_sigma(name)
            ratios[name] = np.inf if s is None else coverage_k * s / req.limit
    return ratios


# ----------------------------------------------------------------------------------
# The bound along one motion, at every end time

_SEARCH_MARGIN = 0.999


@dataclass(frozen=True)
class BoundAlongRun:
    """Cumulative Fisher information of one motion at end times `ends_s` (full-rate scale)."""

    ends_s: np.ndarray
    fisher: np.ndarray          # (len(ends_s), p, p)
    names: tuple[str, ...]
    level: np.ndarray | None    # the level row's information, added at every end time
    K_nominal: tuple[float, ...]
    sample_rate_hz: float

    def bound(self, k: int) -> CramerRaoBound:
        J = self.fisher[k] + (0.0 if self.level is None else self.level)
        return bound_in_report_units(J, self.names, self.K_nominal, float(self.ends_s[k]),
                                     int(round(self.ends_s[k] * self.sample_rate_hz)))

    def shortest(self, requirements: list[Requirement], coverage_k: float, after_s: float = 0.0) -> int | None:
        """Index of the first end time >= after_s whose bound meets every requirement.

        The search keeps a margin of 0.1 % for the decimated sum, so that the plan it
        finds also meets the requirement by the full-rate bound.
        """
        def met(k: int) -> bool:
            return max(requirement_ratios(self.bound(k), requirements, coverage_k).values()) <= _SEARCH_MARGIN
        lo, hi = int(np.searchsorted(self.ends_s, after_s - 1e-9)), len(self.ends_s) - 1
        if hi < lo or not met(hi):
            return None
        while lo < hi:  # the bound only shrinks as samples are added
            mid = (lo + hi) // 2
            lo, hi = (lo, mid) if met(mid) else (mid + 1, hi)
        return lo


    def crossing_s(self, requirements: list[Requirement], coverage_k: float, after_s: float = 0.0) -> float | None:
        """The end time, between grid times, where the worst ratio crosses the search's margin;
        the first allowed end itself when that one already meets (the crossing may lie before it)."""
        k = self.shortest(requirements, coverage_k, after_s)
        if k is None:
            return None
        if k == 0 or self.ends_s[k - 1] < after_s - 1e-9:
            return float(self.ends_s[k])
        before, at = (max(requirement_ratios(self.bound(j), requirements, coverage_k).values()) for j in (k - 1, k))
        fraction = (before - _SEARCH_MARGIN) / (before - at) if np.isfinite(before) and before > at else 1.0
        return float(self.ends_s[k - 1] + fraction * (self.ends_s[k] - self.ends_s[k - 1]))


def bound_along_run(config: SimulationConfig, *, step_s: float = 0.5, evaluation_rate_hz: float = 100.0,
                    level_sigma_arcmin: float | None = 0.5, include_nonlinearity: bool = False) -> BoundAlongRun:
    """Fisher information of config's run ending at every multiple of step_s.

    The sum is taken at evaluation_rate_hz and scaled to the configuration's sample
    rate: for motions with periods of seconds the two differ by far less than 1 %
    (tests/estimator/test_crlb.py checks it), at a tenth of the cost.
    """
    names = parameter_names(include_nonlinearity)
    rate = min(evaluation_rate_hz, config.sample_rate_hz)
    per_step = max(1, int(round(step_s * rate)))
    n_steps = int(np.floor(config.trajectory.duration_s / step_s + 1e-9))
    t = np.arange(n_steps * per_step) / rate
    sigma_mV = config.imperfections.noise_mg * 1e-3 * config.truth.triad.K
    G = output_jacobian(config, t, include_nonlinearity) / sigma_mV[None, :, None]
    G = G.reshape(n_steps, per_step * 3, len(names))
    increments = np.einsum("kmp,kmq->kpq", G, G, optimize=True) * (config.sample_rate_hz / rate)
    with_level = level_sigma_arcmin is not None and config.with_level_check
    return BoundAlongRun(step_s * np.arange(1, n_steps + 1), np.cumsum(increments, axis=0), names,
                         level_information(names, level_sigma_arcmin)
                         if with_level and level_sigma_arcmin is not None else None,
                         tuple(config.K_nominal), config.sample_rate_hz)


# ----------------------------------------------------------------------------------
# The search


@dataclass(frozen=True)
class PlanResult(Generic[L]):
    law: L
    bound: CramerRaoBound
    ratios: dict[str, float]   # coverage_k x bound / limit per required parameter
    met: bool
    binding: str               # the parameter with the largest ratio
    peak_rate_rad_s: float
    peak_acc_rad_s2: float


def time_to_meet(config: SimulationConfig, requirements: list[Requirement], coverage_k: float, *,
                 max_oscillation_s: float = 300.0, step_s: float = 0.5, level_sigma_arcmin: float | None = 0.5,
                 include_nonlinearity: bool = False) -> tuple[float | None, CramerRaoBound]:
    """Shortest motion time (after the still time) of config's law shape that meets the requirements.

    Returns (oscillation_s or None, the bound at that time or at the longest time tried).
    """
    law = config.trajectory
    if not isinstance(law, Law):
        raise PlanError("the oscillation time applies to a motion law, not a static plan")
    run = bound_along_run(replace(config, trajectory=with_motion_s(law, max_oscillation_s)),
                          step_s=step_s, level_sigma_arcmin=level_sigma_arcmin,
                          include_nonlinearity=include_nonlinearity)
    k = run.shortest(requirements, coverage_k, after_s=starts_moving_s(law))  # not mid-start
    if k is None:
        return None, run.bound(len(run.ends_s) - 1)
    return float(run.ends_s[k] - law.still_s), run.bound(k)


def law_peaks(law: Trajectory, rate_hz: float = 200.0) -> tuple[float, float]:
    """Peak rate and acceleration of either axis. A HarmonicLaw's peaks repeat every period after
    its ramp, so the ramp and one longest period cover them; other laws are sampled throughout."""
    start, span = 0.0, law.duration_s
    if isinstance(law, HarmonicLaw):
        start, span = law.still_s, law.still_s + law.ramp_s + max(law.T1_s, law.T2_s)
    t = np.arange(start, min(span, law.duration_s), 1.0 / rate_hz)
    motion = law.evaluate(t)
    return float(np.abs(motion.rate).max()), float(np.abs(motion.acc).max())


def limit_excess(law: Trajectory, limits: StandLimits) -> float:
    """0 when the law is within the limits, else the largest relative overshoot."""
    rate, acc = law_peaks(law, 200.0 if isinstance(law, HarmonicLaw) else 50.0)
    excess = [rate / limits.peak_rate_rad_s - 1, acc / limits.peak_acc_rad_s2 - 1]
    spans = (limits.lambda1_range_rad, limits.lambda2_range_rad)
    if isinstance(law, HarmonicLaw):  # the law swings from -A to +A about 0
        extents = [(-law.A1_rad, law.A1_rad), (-law.A2_rad, law.A2_rad)]
    elif any(span is not None for span in spans):
        angle = law.evaluate(np.arange(0.0, law.duration_s, 0.05)).angle
        extents = [(float(angle[:, i].min()), float(angle[:, i].max())) for i in (0, 1)]
    for axis, span in enumerate(spans):
        if span is not None:
            lo, hi = extents[axis]
            excess.append(max(hi / span[1] if span[1] > 0 else np.inf, lo / span[0] if span[0] < 0 else np.inf) - 1)
    return max(0.0, max(excess))


@dataclass(frozen=True)
class FamilyResult:
    """A family's shortest plan within the limits, and its shortest with the limits relaxed (a bound)."""

    family: str
    best: PlanResult[Law]
    relaxed_s: float | None   # total test time of the relaxed search's best, None when it meets nothing


def _search_family(config: SimulationConfig, family: Family, requirements: list[Requirement], coverage_k: float,
                   limits: StandLimits, *, max_motion_s: float, level_sigma_arcmin: float | None,
                   rng: np.random.Generator, max_iterations: int, population: int,
                   counted: Callable[[], None], evaluation_rate_hz: float) -> tuple[Law, float]:
    """The family's best law (for max_motion_s) and its cost: the total test time when it meets the
    requirement, more than the law's duration when it does not."""
    def cost(x: np.ndarray) -> float:
        counted()
        law = family.law(x, limits, max_motion_s)
        excess = limit_excess(law, limits)
        if excess > 0:
            return 1e4 * (1 + excess)
        run = bound_along_run(replace(config, trajectory=law), level_sigma_arcmin=level_sigma_arcmin,
                              evaluation_rate_hz=evaluation_rate_hz)
        crossing = run.crossing_s(requirements, coverage_k, after_s=starts_moving_s(law))
        if crossing is not None:
            return crossing
        worst = max(requirement_ratios(run.bound(len(run.ends_s) - 1), requirements, coverage_k).values())
        return float(run.ends_s[-1]) * (1 + min(worst, 1e3))

    found = differential_evolution(cost, family.bounds, seed=rng, maxiter=max_iterations, popsize=population,
                                   polish=False, tol=1e-3, init="latinhypercube")
    return family.law(found.x, limits, max_motion_s), float(found.fun)


def _cut_to_meet(config: SimulationConfig, law: Law, requirements: list[Requirement], coverage_k: float, *,
                 max_motion_s: float, level_sigma_arcmin: float | None) -> tuple[Law, CramerRaoBound]:
    """The law cut at the shortest time that meets the requirements (max_motion_s when none does)
    and its bound there, from the cumulative bound at 100 Hz (bound_along_run)."""
    motion_s, bound = time_to_meet(replace(config, trajectory=law), requirements, coverage_k,
                                   max_oscillation_s=max_motion_s, level_sigma_arcmin=level_sigma_arcmin)
    return with_motion_s(law, motion_s or max_motion_s), bound


def _candidates(family: Family, population: int, max_iterations: int) -> int:
    """differential_evolution's most: population x variables, for the first population and each generation."""
    return max(5, population * len(family.bounds)) * (max_iterations + 1)


def _stepper(progress: Callable[[int, int], None] | None, should_stop: Callable[[], bool] | None,
             steps: int) -> Callable[[], None]:
    done = 0

    def counted() -> None:
        nonlocal done
        if should_stop is not None and should_stop():
            raise PlanCancelled(f"the search was cancelled after {done} of {steps - 1} candidate motions")
        done += 1
        if progress is not None:
            progress(min(done, steps - 1), steps)
    return counted


def optimise_plan(config: SimulationConfig, requirements: list[Requirement], coverage_k: float, limits: StandLimits, *,
                  max_oscillation_s: float = 90.0, level_sigma_arcmin: float | None = 0.5,
                  rng: np.random.Generator | None = None, max_iterations: int = 40,
                  population: int = 12, progress: Callable[[int, int], None] | None = None,
                  should_stop: Callable[[], bool] | None = None) -> PlanResult[HarmonicLaw]:
    """The HarmonicLaw of least total time (still + oscillation) that meets the requirements
    at the coverage_k within the limits; when no shape does within max_oscillation_s, the
    one whose worst ratio at max_oscillation_s is least (the best reachable).

    The search's work is counted in steps, one per candidate motion bounded and one for the
    final full-rate bound: `progress(step, steps)` hears of each, and of `steps` at the end
    even when the search converges before its last generation. `should_stop` (a caller's
    Cancel) is asked before each candidate; when it says yes the search raises PlanCancelled."""
    harmonic = families(limits)[0]
    if min(b[1] for b in (harmonic.bounds[0], harmonic.bounds[2])) < 5.0:
        raise PlanError("the stand's angle ranges leave less than 5 deg of swing about zero")
    steps = _candidates(harmonic, population, max_iterations) + 1
    law, _ = _search_family(config, harmonic, requirements, coverage_k, limits, max_motion_s=max_oscillation_s,
                            level_sigma_arcmin=level_sigma_arcmin,
                            rng=np.random.default_rng(0) if rng is None else rng, max_iterations=max_iterations,
                            population=population, counted=_stepper(progress, should_stop, steps),
                            evaluation_rate_hz=100.0)
    cut, _ = _cut_to_meet(config, law, requirements, coverage_k, max_motion_s=max_oscillation_s,
                          level_sigma_arcmin=level_sigma_arcmin)
    best = evaluate_plan(config, cut, requirements, coverage_k, level_sigma_arcmin=level_sigma_arcmin)
    if progress is not None:
        progress(steps, steps)
    return cast(PlanResult[HarmonicLaw], best)  # the harmonic family's laws are HarmonicLaws


# How far the limits are relaxed for each family's lower bound: the rate limit doubled.
RELAXED_RATE = 2.0


def optimise_families(config: SimulationConfig, requirements: list[Requirement], coverage_k: float,
                      limits: StandLimits, *, max_motion_s: float = 45.0, level_sigma_arcmin: float | None = 0.5,
                      seed: int = 0, max_iterations: int = 10, population: int = 5,
                      evaluation_rate_hz: float = 25.0, progress: Callable[[int, int], None] | None = None,
                      should_stop: Callable[[], bool] | None = None) -> list[FamilyResult]:
    """Every family's shortest plan within the limits and, as its lower bound, its shortest with
    the rate limit doubled (RELAXED_RATE); the winner is the shortest that meets the requirement.

    Each family is searched as optimise_plan searches the harmonic one (same cost, same
    CRLB); each family's best is cut where the 100 Hz bound meets the requirement and the winner's
    bound is then taken at the full rate. The relaxed search takes half the generations.
    `progress` and `should_stop` as optimise_plan's."""
    relaxed = replace(limits, peak_rate_rad_s=limits.peak_rate_rad_s * RELAXED_RATE)
    plan = list(zip(families(limits), families(relaxed)))
    relaxed_iterations = max(1, max_iterations // 2)
    steps = sum(_candidates(f, population, max_iterations) + _candidates(f, population, relaxed_iterations)
                for f, _ in plan) + 1
    counted = _stepper(progress, should_stop, steps)

    def search(family: Family, within: StandLimits, iterations: int) -> tuple[Law, float]:
        return _search_family(config, family, requirements, coverage_k, within, max_motion_s=max_motion_s,
                              level_sigma_arcmin=level_sigma_arcmin, rng=np.random.default_rng(seed),
                              max_iterations=iterations, population=population, counted=counted,
                              evaluation_rate_hz=evaluation_rate_hz)
    out = []
    for family, relaxed_family in plan:
        law, _ = search(family, limits, max_iterations)
        cut, bound = _cut_to_meet(config, law, requirements, coverage_k, max_motion_s=max_motion_s,
                                  level_sigma_arcmin=level_sigma_arcmin)
        loose, loose_s = search(relaxed_family, relaxed, relaxed_iterations)
        out.append(FamilyResult(family.name, plan_result(cut, bound, requirements, coverage_k),
                                loose_s if loose_s <= loose.duration_s else None))
    # the winner's bound at the full sample rate, as optimise_plan's
    first = winner(out)
    out[out.index(first)] = replace(first, best=evaluate_plan(config, first.best.law, requirements, coverage_k,
                                                              level_sigma_arcmin=level_sigma_arcmin))
    if progress is not None:
        progress(steps, steps)
    return out


def winner(results: list[FamilyResult]) -> FamilyResult:
    """The shortest plan that meets the requirement; the closest to it when none does."""
    return min(results, key=lambda r: (not r.best.met, r.best.law.duration_s if r.best.met
                                       else r.best.ratios[r.best.binding]))


def seed_law_plan(config: SimulationConfig, requirements: list[Requirement], coverage_k: float, *,
                  max_oscillation_s: float = 90.0, level_sigma_arcmin: float | None = 0.5) -> PlanResult[HarmonicLaw]:
    """The seed's law (eq. 9) with the oscillation time that meets the requirements, for
    comparison beside an optimised plan; the 90 s law when it does not meet them."""
    seed = HarmonicLaw()
    oscillation_s, _ = time_to_meet(replace(config, trajectory=seed), requirements, coverage_k,
                                    max_oscillation_s=max(max_oscillation_s, seed.oscillation_s),
                                    level_sigma_arcmin=level_sigma_arcmin)
    law = replace(seed, oscillation_s=oscillation_s) if oscillation_s else seed
    return evaluate_plan(config, law, requirements, coverage_k, level_sigma_arcmin=level_sigma_arcmin)


def evaluate_plan(config: SimulationConfig, law: L, requirements: list[Requirement], coverage_k: float,
                  *, level_sigma_arcmin: float | None = 0.5) -> PlanResult[L]:
    """The bound of a law at the configuration's full sample rate, against the requirements."""
    bound = cramer_rao(replace(config, trajectory=law), level_sigma_arcmin=level_sigma_arcmin)
    return plan_result(law, bound, requirements, coverage_k)


def plan_result(law: L, bound: CramerRaoBound, requirements: list[Requirement], coverage_k: float) -> PlanResult[L]:
    ratios = requirement_ratios(bound, requirements, coverage_k)
    binding = max(ratios, key=ratios.__getitem__)
    rate, acc = law_peaks(law)
    return PlanResult(law, bound, ratios, ratios[binding] <= 1.0, binding, rate, acc)
