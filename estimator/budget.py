"""The seed's methodical error budget (ch. 2; METHOD.md section 5, item 4) for an actual run.

Three effects the filter's model leaves out, each as the bias error it causes, in mg:

- temperature drift of the biases: the seed's 0.2 mg/min at 10 degC/h over the run where the
  run reports no temperature (assumed); the seed's slope times the run's measured change where
  it reports one; what u(k_T) leaves of the change where the filter estimated k_T;
- angle-sensor delay tau: the platter's attitude is read tau late, which tilts the
  projected gravity by rate * tau: g * peak_rate * tau (seed: 10 us at 75 deg/s, 0.01 mg);
- linearisation: the second-order terms a first-order error model drops for the run's
  angles, g * (a^2 / 2 + a * |dlambda2|) with a the largest misalignment (seed: ~0.2 mg
  for 1 deg and 30 arcmin). The exact model here relinearises every step, so this entry
  says what a first-order filter would lose, not an error of this one.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

DRIFT_MG_PER_MIN = 0.2
SEED_WARMING_C_PER_H = 10.0
# The slope the seed's figure implies: 0.2 mg/min at 10 degC/h is 1.2 mg/degC.
SEED_K_T_MG_PER_C = DRIFT_MG_PER_MIN * 60.0 / SEED_WARMING_C_PER_H


@dataclass(frozen=True)
class BudgetItem:
    name: str
    mg: float
    basis: str


@dataclass(frozen=True)
class MethodicalBudget:
    items: tuple[BudgetItem, ...]

    @property
    def total_rss_mg(self) -> float:
        return float(sum(i.mg**2 for i in self.items) ** 0.5)

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> MethodicalBudget:
        return cls(tuple(BudgetItem(i["name"], float(i["mg"]), i["basis"]) for i in doc["items"]))

    def to_json(self) -> dict[str, Any]:
        return {"items": [{"name": i.name, "mg": i.mg, "basis": i.basis} for i in self.items],
                "total_rss_mg": self.total_rss_mg}

    def format(self) -> str:
        lines = ["methodical error budget (seed ch. 2), bias-equivalent:"]
        lines += [f"  {i.name:<16} {i.mg:8.3f} mg   {i.basis}" for i in self.items]
        lines.append(f"  {'total (rss)':<16} {self.total_rss_mg:8.3f} mg")
        return "\n".join(lines)


def assumed_temperature(duration_s: float) -> BudgetItem:
    """A run without a temperature: the seed's assumed drift over the run."""
    return BudgetItem("temperature", DRIFT_MG_PER_MIN * duration_s / 60.0,
                      f"assumed (the run reports no temperature): the seed's {DRIFT_MG_PER_MIN:g} mg/min "
                      f"({SEED_WARMING_C_PER_H:g} degC/h) over {duration_s:.0f} s")


def measured_temperature(change_C: float, rate_C_per_h: float, duration_s: float) -> BudgetItem:
    """A run whose temperature changed too little to show k_T: the seed's slope times the measured change."""
    return BudgetItem("temperature", SEED_K_T_MG_PER_C * abs(change_C),
                      f"measured: temp_C changed {change_C:+.3g} degC ({rate_C_per_h:+.3g} degC/h) over "
                      f"{duration_s:.0f} s, at the seed's k_T {SEED_K_T_MG_PER_C:g} mg/degC (too small a "
                      "change to estimate k_T)")


def run_temperature(t_s: np.ndarray, temp_C: np.ndarray | None, duration_s: float) -> BudgetItem:
    """The temperature item of a run judged from its samples alone: assumed without temp_C,
    else the seed's slope times the change of a straight line fitted to temp_C."""
    if temp_C is None or len(t_s) < 2:
        return assumed_temperature(duration_s)
    rate_C_per_s = float(np.polyfit(t_s - t_s[0], temp_C, 1)[0])
    return measured_temperature(rate_C_per_s * float(t_s[-1] - t_s[0]), rate_C_per_s * 3600.0, duration_s)


def estimated_temperature(u_k_T_mg_per_C: float, change_C: float) -> BudgetItem:
    """A run whose temperature showed k_T: the filter took the drift out; u(k_T) times the change remains."""
    return BudgetItem("temperature", u_k_T_mg_per_C * abs(change_C),
                      f"estimated: k_T is a state of the filter (its u inside type A); u(k_T) "
                      f"{u_k_T_mg_per_C:.3g} mg/degC over the measured {change_C:+.3g} degC")


def methodical_budget(duration_s: float, peak_rate_rad_s: float, largest_angle_rad: float,
                      dlambda2_rad: float | None, delay_s: float = 1e-5,
                      temperature: BudgetItem | None = None) -> MethodicalBudget:
    """The budget from the run's duration, its peak platter rate and its estimated angles;
    temperature: the run's temperature item (default: assumed_temperature)."""
    a = abs(largest_angle_rad)
    dl2 = abs(dlambda2_rad) if dlambda2_rad is not None else 0.0
    return MethodicalBudget((
        temperature or assumed_temperature(duration_s),
        BudgetItem("angle delay", 1e3 * peak_rate_rad_s * delay_s,
                   f"tau = {delay_s * 1e6:g} us at the platter's peak angular rate |w| = "
                   f"{peak_rate_rad_s * 57.29578:.1f} deg/s (both axes' rates combined; each axis alone "
                   "peaks lower, as simulate and plan report)"),
        BudgetItem("linearisation", 1e3 * (a**2 / 2 + a * dl2),
                   f"first-order model, angles up to {a * 3437.747:.0f}' and dlambda2 {dl2 * 3437.747:.0f}' "
                   "(relinearised here)"),
    ))
