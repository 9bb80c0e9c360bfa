"""The dynamic plans the procedures step offers (Qt-free, run by the engine): the seed's law (eq. 9),
cut or lengthened to the requirement, and the shortest plan for this accuracy, both bounded for this
module.

The shortest plan is estimator.plan_optimise's search for the session's requirement
(seed eqs. 6-8 from the accuracy class) at the session's coverage factor k (U = k x bound,
the results step's rule), within the connected
stand's limits, at the module's sample rate and measured noise. Like `triadcal plan
--optimise` for Table 2, the search leaves dK out when even the seed's law of the search's
longest time cannot reach it at that k (15 mg of noise cannot: METHOD.md section 7); the page says so.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from triadcal.app.session.report_units import LABELS, UNITS
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import TriadParams
from triadcal.estimator.plan_optimise import (
    PlanError,
    PlanResult,
    Requirement,
    evaluate_plan,
    law_peaks,
    optimise_plan,
    parse_requirements,
    time_to_meet,
)
from triadcal.estimator.requirements import stand_requirements
from triadcal.estimator.simulate import Imperfections, SimulationConfig, Truth
from triadcal.estimator.trajectory import HarmonicLaw

MAX_SEARCH_OSCILLATION_S = 90.0  # the seed's own oscillation: a shortest plan is never longer


def planning_config(settings, law: HarmonicLaw, sample_rate_hz: float, noise_mg: float) -> SimulationConfig:
    """This module (nominal truth) on this law at the measured rate and noise: what the planner bounds."""
    nominal_triad = TriadParams(K=np.array(settings.K_nominal, float), W0=np.array(settings.W0_nominal, float))
    return SimulationConfig(Truth(nominal_triad), law,
                            sample_rate_hz=sample_rate_hz,
                            R_nominal_m=tuple(r / 1e3 for r in settings.R_nominal_mm),
                            K_nominal=settings.K_nominal, W0_nominal=settings.W0_nominal,
                            imperfections=Imperfections(noise_mg=noise_mg),
                            with_level_check=settings.level_check is not None)


def level_sigma(settings) -> float | None:
    return settings.level_check.sigma_arcmin if settings.level_check is not None else None


@dataclass(frozen=True)
class PlanningConditions:
    """What both plans are bounded for; taken in the GUI thread, used in a worker."""

    settings: object          # app.gui.controller.SessionSettings
    limits: StandLimits       # the connected stand's
    sample_rate_hz: float
    noise_mg: float

    def config(self, law: HarmonicLaw) -> SimulationConfig:
        return planning_config(self.settings, law, self.sample_rate_hz, self.noise_mg)


def requirement_text(settings, peak_rate_rad_s: float, dropped: tuple[str, ...]) -> str:
    """The session's requirement in the planner's syntax for a test at this peak rate:
    dR's requirement depends on it (seed eq. 8: dW0 = lambda'^2 dR)."""
    r = stand_requirements(settings.accuracy_class_mg, settings.range_g, float(np.degrees(peak_rate_rad_s)))
    parts = {"W0": f"{r.dW0_mg:.4g}mg", "K": f"{r.dK_percent:.4g}%", "angles": f"{r.dalpha_arcmin:.4g}arcmin",
             "dR": f"{r.dR_mm:.4g}mm"}
    return ",".join(f"{k}={v}" for k, v in parts.items() if k not in dropped)


def readable_requirement(text: str) -> str:
    """A requirement in the planner's syntax in the page's words, the names and units of the
    results' tables: "W0=0.5818mg,angles=4arcmin,dR=1.912mm" -> "dW0 0.58 mg, angles 4′, dR 1.9 mm"."""
    def limit(req: Requirement) -> str:
        value, unit = f"{float(f'{req.limit:.2g}'):g}", UNITS[req.names[0]]  # two digits, no exponent
        return f"{value}′" if unit == "arcmin" else f"{value} {unit}"

    return ", ".join(f"{_group_label(req)} {limit(req)}" for req in parse_requirements(text))


def _group_label(req: Requirement) -> str:
    """One parameter's label; a group's when its labels share one name before the axis ("dW0 x" -> "dW0"),
    else the group's own name ("angles")."""
    labels = [LABELS[name] for name in req.names]
    if len(labels) == 1:
        return labels[0]
    heads = {label.rpartition(" ")[0] for label in labels}
    return heads.pop() if len(heads) == 1 and "" not in heads else req.label


def unreachable_groups(conditions: PlanningConditions) -> tuple[str, ...]:
    """("K",) when even the seed's law over the longest search time cannot reach dK at the session's k."""
    r = stand_requirements(conditions.settings.accuracy_class_mg, conditions.settings.range_g)
    longest = replace(HarmonicLaw(), oscillation_s=MAX_SEARCH_OSCILLATION_S)
    seconds, _ = time_to_meet(conditions.config(longest), parse_requirements(f"K={r.dK_percent:.4g}%"),
                              conditions.settings.coverage_k,
                              max_oscillation_s=MAX_SEARCH_OSCILLATION_S,
                              level_sigma_arcmin=level_sigma(conditions.settings))
    return ("K",) if seconds is None else ()


@dataclass(frozen=True)
class PlanComparison:
    """Both plans, each against the requirement at its own peak rate, at the session's k;
    shortest is None until searched."""

    dropped: tuple[str, ...]
    seed_requirement: str
    seed: PlanResult
    shortest_requirement: str | None
    shortest: PlanResult | None


def compare_plans(conditions: PlanningConditions, seed_law: HarmonicLaw, shortest: PlanResult | None = None,
                  *, search: bool = False, rng: np.random.Generator | None = None, iterations: int = 20,
                  population: int = 10, progress=None, should_stop=None) -> PlanComparison:
    """The seed's law as set, and the shortest plan: searched when `search`, else the one given
    (re-evaluated, since the rate, noise or level reading may have changed). `progress` and
    `should_stop` are the search's (estimator.plan_optimise.optimise_plan).

    The search meets the requirement at the stand's peak rate, the tightest dR any plan
    within the limits needs, so the plan it finds also meets the one at its own rate.
    """
    dropped, sigma = unreachable_groups(conditions), level_sigma(conditions.settings)

    def evaluate(law, dropped=dropped):
        text = requirement_text(conditions.settings, law_peaks(law)[0], dropped)
        return text, evaluate_plan(conditions.config(law), law, parse_requirements(text),
                                   conditions.settings.coverage_k,
                                   level_sigma_arcmin=sigma)

    # The seed's law as set is judged by the whole requirement; the search, bounded to the seed's own
    # oscillation time, leaves out what no plan that long reaches.
    seed_text, seed = evaluate(seed_law, ())
    if search:
        rate = conditions.limits.peak_rate_rad_s
        if not (np.isfinite(rate) and rate > 0):
            raise PlanError("the connected stand states no peak rate: the search needs the stand's limits")
        wanted = parse_requirements(requirement_text(conditions.settings, rate, dropped))
        shortest = optimise_plan(conditions.config(seed_law), wanted, conditions.settings.coverage_k, conditions.limits,
                                 max_oscillation_s=MAX_SEARCH_OSCILLATION_S, level_sigma_arcmin=sigma,
                                 rng=np.random.default_rng(0) if rng is None else rng,
                                 max_iterations=iterations, population=population, progress=progress,
                                 should_stop=should_stop)
    if shortest is None:
        return PlanComparison(dropped, seed_text, seed, None, None)
    return PlanComparison(dropped, seed_text, seed, *evaluate(shortest.law))


def describe_law(law: HarmonicLaw) -> str:
    return (f"A1 = {np.degrees(law.A1_rad):.1f} deg, T1 = {law.T1_s:.2f} s, A2 = {np.degrees(law.A2_rad):.1f} deg, "
            f"T2 = {law.T2_s:.2f} s; still {law.still_s:.1f} s, oscillation {law.oscillation_s:.1f} s "
            f"(smooth start {law.ramp_s:.1f} s)")


# The seed's law cut or lengthened to a requirement: up to this long, with this margin over the bound's
# time (a filter at the bound meets a requirement sized exactly to it only half the time).
MAX_OSCILLATION_S = 600.0
PROPOSAL_MARGIN = 1.1


def shortest_oscillation(settings, law: HarmonicLaw, sample_rate_hz: float, noise_mg: float) -> float | None:
    """The shortest oscillation of this law whose bound meets the requirement at the session's k
    (the results step's pass rule, U = k x bound); None when MAX_OSCILLATION_S is not enough."""
    r = settings.requirement()
    wanted = parse_requirements(f"W0={r.dW0_mg:.6g}mg,K={r.dK_percent:.6g}%,angles={r.dalpha_arcmin:.6g}arcmin,"
                                f"dR={r.dR_mm:.6g}mm")
    seconds, _ = time_to_meet(planning_config(settings, law, sample_rate_hz, noise_mg), wanted, settings.coverage_k,
                              max_oscillation_s=MAX_OSCILLATION_S, level_sigma_arcmin=level_sigma(settings))
    return seconds


def proposed_oscillation(needed_s: float) -> float:
    """The oscillation planned for a requirement the bound meets after needed_s: with the margin, whole seconds."""
    return min(MAX_OSCILLATION_S, float(np.ceil(needed_s * PROPOSAL_MARGIN)))
