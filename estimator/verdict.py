"""One verdict for the results step, the CLI and the report (METHOD.md section 10).

A parameter passes its requirement when the expanded uncertainty U = k u is within it,
u the result's sigma (the combined standard uncertainty) in deviation units (dK %, dW0 mg,
arcmin, mm) and k the session's coverage factor. With the truth (a simulated run) each
verdict also carries the error, and whether the truth lies inside value +- U.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .deviation import deviation, deviation_sigma, deviation_unit
from .nominal import Nominal
from .requirements import RequirementStatus, StandRequirements, requirement_status
from .results import CalibrationResult
from .uncertainty import DEFAULT_COVERAGE_K

INCOMPLETE = "incomplete"


@dataclass(frozen=True)
class Verdict:
    name: str
    unit: str               # deviation unit
    value: float | None     # deviation from nominal
    sigma: float | None     # u, the combined standard uncertainty
    required: float | None
    k: float                # coverage factor
    error: float | None = None  # against the truth, when the session has it

    @property
    def expanded(self) -> float | None:
        """U = k u."""
        return None if self.sigma is None else self.k * self.sigma

    @property
    def status(self) -> RequirementStatus:
        return requirement_status(self.value, self.sigma, self.required, self.k)

    @property
    def truth_inside(self) -> bool | None:
        """Whether the truth lies within value +- U (None without the truth or a sigma)."""
        if self.error is None or self.expanded is None:
            return None
        return abs(self.error) <= self.expanded


def judge(result: CalibrationResult, nominal: Nominal, requirement: StandRequirements,
          k: float = DEFAULT_COVERAGE_K, truth: CalibrationResult | None = None,
          names: Iterable[str] | None = None) -> list[Verdict]:
    """A verdict per parameter of the result (or of `names`, in that order, where it has them)."""
    if not k > 0:
        raise ValueError(f"the coverage factor k must be positive, got {k!r}")
    values, sigmas = result.flat(), result.flat_sigma()
    true = truth.flat() if truth is not None else {}
    out = []
    for name in (values if names is None else [n for n in names if n in values]):
        dev = deviation(name, values[name], nominal)
        t = deviation(name, true.get(name), nominal)
        out.append(Verdict(name, deviation_unit(name), dev, deviation_sigma(name, sigmas.get(name), nominal),
                           requirement.required(name), k, None if dev is None or t is None else dev - t))
    return out


def overall(verdicts: list[Verdict]) -> str:
    """pass when every required parameter passes; fail when one fails; else incomplete (one
    required parameter unobservable or without a sigma) or '-' (nothing required)."""
    statuses = {v.status for v in verdicts if v.required is not None}
    if RequirementStatus.FAIL in statuses:
        return RequirementStatus.FAIL
    if statuses and statuses <= {RequirementStatus.PASS}:
        return RequirementStatus.PASS
    return INCOMPLETE if statuses else RequirementStatus.NOT_REQUIRED


def rule_text(k: float, requirement: StandRequirements | None = None) -> str:
    """The verdict header: the rule, k, and the peak rate dR's requirement was computed at."""
    text = f"pass when U = k·u ≤ required, k = {k:g}"
    if requirement is not None:
        text += f"; dR required {requirement.dR_mm:.2g} mm at a peak rate of {requirement.peak_rate_deg_s:.3g} deg/s"
    return text
