"""The run's temperature as the dynamic filter uses it (docs/dynamic.md, the thermal term).

The filter holds k_T (g per degC, one per axis) as states whenever the run reports a
temperature: each step's bias is W0 + k_T (T_step - T_ref), T_step the mean temp_C over the
step's samples and T_ref the warm-up's. Whether the run SHOWED k_T is decided after it: the
data must have carried at least three quarters of the information on every axis's slope
(posterior sigma at most half the prior's). A run that showed it reports k_T and its u; one
that did not reports null and its budget takes the measured change at the seed's slope.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..budget import BudgetItem, estimated_temperature, measured_temperature

# Posterior over prior sigma of k_T at most this on every axis: the run showed k_T.
OBSERVED_SIGMA_RATIO = 0.5


def step_means(temp_C: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Mean temperature of each step's samples: step j has bounds[j] + 1 .. bounds[j + 1]."""
    first = int(bounds[0]) + 1
    chunk = temp_C[first:int(bounds[-1]) + 1]
    means: np.ndarray = np.add.reduceat(chunk, bounds[:-1] - bounds[0]) / np.diff(bounds)
    return means


@dataclass
class TemperatureLine:
    """A straight-line fit of the steps' temperatures against time, kept as running sums (time
    from the first step, so the sums stay well conditioned over hours)."""

    reference_C: float
    _sums: np.ndarray = field(default_factory=lambda: np.zeros(5))   # n, t, T, t^2, t T
    _first_s: float | None = None
    _last_s: float = 0.0

    def add(self, t_s: np.ndarray, temp_C: np.ndarray) -> None:
        if not len(t_s):
            return
        if self._first_s is None:
            self._first_s = float(t_s[0])
        t = t_s - self._first_s
        self._sums += (len(t), t.sum(), temp_C.sum(), (t * t).sum(), (t * temp_C).sum())
        self._last_s = float(t[-1])

    @property
    def rate_C_per_s(self) -> float:
        n, st, sT, stt, stT = self._sums
        det = n * stt - st * st
        return float((n * stT - st * sT) / det) if n > 1 and det > 0 else 0.0

    @property
    def change_C(self) -> float:
        """The fitted change over the steps: what the biases drifted through."""
        return self.rate_C_per_s * self._last_s


def observed(posterior_sigma: np.ndarray, prior_sigma: np.ndarray) -> bool:
    return bool(np.all(posterior_sigma <= OBSERVED_SIGMA_RATIO * prior_sigma))


def temperature_item(line: TemperatureLine, showed: bool, u_k_T_mg_per_C: float, duration_s: float) -> BudgetItem:
    if showed:
        return estimated_temperature(u_k_T_mg_per_C, line.change_C)
    return measured_temperature(line.change_C, line.rate_C_per_s * 3600.0, duration_s)


def summary(line: TemperatureLine, showed: bool) -> dict[str, object]:
    """The result's extra["thermal"]: what the run's temperature was and what the filter made of it."""
    return {"reference_C": line.reference_C, "change_C": line.change_C, "rate_C_per_h": line.rate_C_per_s * 3600.0,
            "k_T": ("estimated (a filter state)" if showed else
                    f"not shown: the run's temperature changed too little (posterior sigma above "
                    f"{OBSERVED_SIGMA_RATIO:g} of the prior); reported as null"),
            "W0_at": "reference_C, the temperature of the filter's warm-up"}
