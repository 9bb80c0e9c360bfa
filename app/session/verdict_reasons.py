"""Why a parameter failed its requirement, in words, and what would make it pass (Qt-free).

A failed verdict is U = k u > required. What u is made of says why: a static result's budget
names its largest part (the stand's levelling, its angle sensors, or the outputs' noise); a
dynamic result's u is the filter's, which falls as 1/sqrt(T) with the oscillation time T, so
the oscillation that would meet the requirement is about T (U / required)^2 with a margin (the
planner's Cramér-Rao bound in step 5 gives it exactly).
"""
from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

from triadcal.estimator.methods import METHODS
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.requirements import RequirementStatus
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.verdict import Verdict

from .report_units import LABELS

# A plan sized exactly to the requirement passes it by chance half the time; and u falls a little
# slower than 1/sqrt(T) (the still time and the ramp do not grow with T): 1/sqrt(T) with this margin
# stays above the planner's exact figure (tests/app/session/test_verdict_reasons.py).
PLAN_MARGIN = 1.25
NEEDS_LEVEL_READING = ("delta_lambda2", "gamma_y", "gamma_z")  # METHOD.md section 2


@dataclass(frozen=True)
class Reason:
    """Why one parameter fails, with its fix; where the fix is a longer plan, which time and how long."""

    text: str
    plan_time: str | None = None   # "oscillation" or "dwell"
    seconds: float | None = None


@dataclass(frozen=True)
class ReasonContext:
    """What the session knows beyond the results: the steps' readings and the plans that ran."""

    level_check: LevelCheck | None = None
    levelled_within_arcmin: float | None = None   # what step 3 confirmed
    oscillation_s: float | None = None            # the dynamic run's
    dwell_s: float | None = None                  # the static run's
    stand_levelling_arcmin: tuple[float, float] | None = None  # (dpsi, dtheta_c) the dynamic run estimated


def reasons(method: str, verdicts: list[Verdict], result: CalibrationResult,
            context: ReasonContext) -> dict[str, Reason]:
    """A reason with its fix for each parameter that fails or is not observable."""
    out = {}
    for v in verdicts:
        if v.status == RequirementStatus.NOT_OBSERVABLE:
            out[v.name] = Reason(_unobservable(method, v.name))
        elif v.status == RequirementStatus.FAIL:
            out[v.name] = _failed(method, v, result, context)
    return out


def summary(reasons_of: dict[str, Reason]) -> list[str]:
    """The reasons, each once, with the parameters it applies to: 'the stand is ... (dW0 x, αx)'.
    Where the fix is a longer plan, the times differ per parameter: the longest is the one to plan."""
    grouped: dict[str, list[str]] = defaultdict(list)
    longest: dict[str, Reason] = {}
    for name, reason in reasons_of.items():
        key = reason.text if reason.plan_time is None else reason.plan_time
        grouped[key].append(LABELS.get(name, name))
        if reason.plan_time is not None and (reason.plan_time not in longest
                                             or (reason.seconds or 0.0) > (longest[key].seconds or 0.0)):
            longest[key] = reason
    return [f"{longest[key].text if key in longest else key} ({', '.join(names)})" for key, names in grouped.items()]


def _unobservable(method: str, name: str) -> str:
    if not METHODS[method].sees_orientation:
        return f"the {method} method sees |f| = 1 g only, not the triad's orientation: use the static or dynamic method"
    if name in NEEDS_LEVEL_READING:
        return "not separable without the extra step's level reading: do step 4 (δψ − δλ₂) and run again"
    return "not observable by this method"


def _failed(method: str, v: Verdict, result: CalibrationResult, context: ReasonContext) -> Reason:
    ratio = v.expanded / v.required if v.expanded and v.required else math.nan
    if method == "dynamic":
        if context.oscillation_s is None or not math.isfinite(ratio):
            return Reason("the filter's u is above the requirement: a longer oscillation (plan it in step 5)")
        needed = math.ceil(context.oscillation_s * ratio**2 * PLAN_MARGIN / 10.0) * 10
        return Reason(f"needs about {needed:.0f} s of oscillation at this noise, not {context.oscillation_s:.0f} s "
                      "(u falls as 1/√T): plan it in step 5 (Cut the seed's law)", "oscillation", needed)
    return _static_reason(method, v, ratio, result, context)


def _static_reason(method: str, v: Verdict, ratio: float, result: CalibrationResult,
                   context: ReasonContext) -> Reason:
    budget = result.uncertainty_budget
    part = budget.parameters.get(v.name) if budget is not None else None
    if part is None:
        return Reason("its u is above the requirement")
    sources = {s.source: s.contribution for s in part.type_b}
    largest = max(sources, key=lambda s: sources[s], default=None)
    if largest is None or part.type_a >= sources[largest]:
        if context.dwell_s is None or not math.isfinite(ratio):
            return Reason("the outputs' noise in the dwells: dwell longer")
        dwell = math.ceil(context.dwell_s * ratio**2 * PLAN_MARGIN)
        return Reason(f"the outputs' noise: dwell about {dwell:.0f} s a position, not {context.dwell_s:.0f} s "
                      "(plan it in step 5)", "dwell", dwell)
    if largest.startswith("levelling"):
        spec = next(s.sigma_arcmin for s in part.type_b if s.source == largest)
        return Reason(_levelling(method, spec, context))
    if largest.startswith("angle sensors"):
        spec = next(s.sigma_arcmin for s in part.type_b if s.source == largest)
        return Reason(f"the stand's angle sensors (±{spec:.2g}′ stated) limit it: a stand with finer angle "
                      "sensors, or the dynamic method")
    if largest.startswith("angle zero"):   # one offset at every position: the dynamic run measures it
        spec = next(s.sigma_arcmin for s in part.type_b if s.source == largest)
        return Reason(f"the zeros of the stand's angle sensors (±{spec:.2g}′ stated) limit it: the dynamic method, "
                      "or this static run corrected by a dynamic one (--levelling-from)")
    return Reason(f"{largest} limits it")


def _levelling(method: str, spec_arcmin: float, context: ReasonContext) -> str:
    """Found off level beyond what step 3 confirmed, or limited by the levelling the budget takes."""
    if METHODS[method].derived_from is not None:   # levelled by the dynamic run's estimate
        return "the dynamic run's levelling estimate limits it: a longer dynamic run"
    found, off = "", None
    if context.stand_levelling_arcmin is not None:
        dpsi, dtheta = context.stand_levelling_arcmin
        found, off = f"the dynamic run found the stand off level by δψ {dpsi:+.3g}′, δθc {dtheta:+.3g}′", \
            max(abs(dpsi), abs(dtheta))
    elif context.level_check is not None:
        off = abs(context.level_check.delta_psi_minus_delta_lambda2_arcmin)
        found = f"the level read the stand {off:.3g}′ off level"
    confirmed = context.levelled_within_arcmin
    if off is None or (confirmed is not None and off <= confirmed):
        return (f"the stand's levelling (±{spec_arcmin:.2g}′ taken) limits it: level it finer and confirm that in "
                "step 3, or use the dynamic method")
    said = "" if confirmed is None else f" (step 3 confirmed ±{confirmed:.2g}′)"
    fix = "level the stand and run again, or use " + (
        "the corrected static (the dynamic run's levelling)" if context.stand_levelling_arcmin is not None
        else "the dynamic method")
    return f"{found}{said}: {fix}"
