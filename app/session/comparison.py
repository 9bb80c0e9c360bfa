"""What the results step shows, computed without Qt: pass/fail against the requirement
(estimator.verdict's one rule), static, static corrected by the dynamic run's levelling
and dynamic side by side in the form of seed Table 5, the dR consistency check.
"""
from __future__ import annotations

from dataclasses import dataclass

from triadcal.estimator.levelling import LevellingSourceError, StandCorrection
from triadcal.estimator.nominal import Nominal
from triadcal.estimator.requirements import StandRequirements
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.uncertainty import DEFAULT_COVERAGE_K
from triadcal.estimator.verdict import Verdict
from triadcal.estimator.verdict import judge as verdicts_of

from .report_units import LABELS, RESULT_ROWS, UNITS, absolute_label


def corrected_static(static_run: RunData, dynamic: CalibrationResult) -> CalibrationResult | None:
    """The static run corrected for the stand's errors the session's dynamic run estimated;
    None when that run could not separate them (no level reading)."""
    try:
        correction = StandCorrection.from_result(dynamic, "dynamic run of this session")
    except LevellingSourceError:
        return None
    return calibrate_static(static_run, correction=correction)


def judge(result: CalibrationResult, nominal: Nominal, requirement: StandRequirements,
          k: float = DEFAULT_COVERAGE_K) -> list[Verdict]:
    """The results step's verdicts: the parameters it displays, by the one rule (estimator.verdict)."""
    return verdicts_of(result, nominal, requirement, k, names=RESULT_ROWS)


@dataclass(frozen=True)
class ComparisonRow:
    """One parameter in seed Table 5's form (absolute K in mV/g and W0 in mV)."""

    name: str
    label: str
    unit: str
    values: dict[str, float | None]  # method -> value
    sigmas: dict[str, float | None]
    difference: float | None         # second column minus the first


def _absolute(name: str) -> tuple[str, str]:
    if name.startswith("K_") and len(name) == 3:
        return absolute_label(name), "mV/g"
    if name.startswith("W0_"):
        return absolute_label(name), "mV"
    return LABELS[name], UNITS[name]


def comparison_rows(results: dict[str, CalibrationResult], methods: tuple[str, ...]) -> list[ComparisonRow]:
    """Rows for the given methods in order (e.g. ("static", "dynamic") or with "truth" added);
    the difference is methods[1] - methods[0] where both have a value."""
    present = [m for m in methods if m in results]
    rows = []
    for name in RESULT_ROWS:
        values = {m: results[m].flat().get(name) for m in present}
        if all(v is None for v in values.values()):
            continue
        sigmas = {m: results[m].flat_sigma().get(name) for m in present}
        difference = None
        if len(present) >= 2 and values[present[0]] is not None and values[present[1]] is not None:
            difference = values[present[1]] - values[present[0]]
        label, unit = _absolute(name)
        rows.append(ComparisonRow(name, label, unit, values, sigmas, difference))
    return rows


@dataclass(frozen=True)
class LeverArmCheck:
    """The dynamic method's dR against the fixture's known offset (seed ch. 4): each axis
    agrees when the difference is within the tolerance (Table 2's dR) or within 3 sigma
    of the estimate, whichever is larger; a run too short to resolve dR is not failed
    for its own noise."""

    estimated_mm: tuple[float, float, float]
    sigma_mm: tuple[float | None, float | None, float | None]
    known_mm: tuple[float, float, float]
    tolerance_mm: float

    @property
    def differences_mm(self) -> tuple[float, float, float]:
        return tuple(e - k for e, k in zip(self.estimated_mm, self.known_mm))

    @property
    def allowed_mm(self) -> tuple[float, float, float]:
        return tuple(max(self.tolerance_mm, 3.0 * (s or 0.0)) for s in self.sigma_mm)

    @property
    def passed(self) -> bool:
        return all(abs(d) <= a for d, a in zip(self.differences_mm, self.allowed_mm))

    def text(self) -> str:
        diffs = ", ".join(f"{d:+.1f}" for d in self.differences_mm)
        allowed = ", ".join(f"{a:.1f}" for a in self.allowed_mm)
        verdict = "consistent" if self.passed else "NOT consistent"
        return (f"dR estimated ({', '.join(f'{e:.1f}' for e in self.estimated_mm)}) mm vs known fixture offset "
                f"({', '.join(f'{k:.1f}' for k in self.known_mm)}) mm: differences ({diffs}) mm, allowed "
                f"({allowed}) mm (max of {self.tolerance_mm:.1f} mm and 3 sigma): {verdict}")


def lever_arm_check(result: CalibrationResult, known_mm, tolerance_mm: float) -> LeverArmCheck | None:
    """None when the result has no dR (static and scalar methods) or no offset is known."""
    dR = result.values.delta_R_mm
    if known_mm is None or dR is None or any(v is None for v in dR):
        return None
    sigma = result.sigma.delta_R_mm if result.sigma is not None and result.sigma.delta_R_mm else (None,) * 3
    return LeverArmCheck(tuple(float(v) for v in dR), tuple(sigma), tuple(float(k) for k in known_mm),
                         float(tolerance_mm))
