"""The estimate history of a dynamic calibration: value and sigma per filter step."""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .layout import LEVEL_DEPENDENT, PARAMETERS, Nominal, flat_dicts


@dataclass
class EstimateHistory:
    """Value and 1-sigma of every parameter per filter step (for plots like seed Figs. 6-11)."""

    nominal: Nominal
    separable: bool
    names: tuple[str, ...] = PARAMETERS     # layout.parameter_names(options.nonlinearity)
    _t: list = field(default_factory=list)
    _p: list = field(default_factory=list)
    _s: list = field(default_factory=list)
    _still: list = field(default_factory=list)

    def append(self, t: float, p: np.ndarray, sigma: np.ndarray, still: bool) -> None:
        self._t.append(t)
        self._p.append(p.copy())
        self._s.append(sigma)
        self._still.append(still)

    def __len__(self) -> int:
        return len(self._t)

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self._t)

    def _hide(self, table: np.ndarray) -> np.ndarray:
        if not self.separable:
            table[:, [PARAMETERS.index(n) for n in LEVEL_DEPENDENT]] = np.nan
        return table

    @property
    def values(self) -> np.ndarray:
        """(k, p) in report units; NaN where a parameter is not separable."""
        return self._hide(self.nominal.to_report(np.reshape(self._p, (-1, len(self.names)))))

    @property
    def sigma(self) -> np.ndarray:
        return self._hide(np.reshape(self._s, (-1, len(self.names))) * self.nominal.report_scale(len(self.names)))

    @property
    def regime(self) -> list[str]:
        return ["still" if s else "oscillation" for s in self._still]

    def to_csv(self, path) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        values, sigma = self.values, self.sigma
        with open(path, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["t_s", "regime", *self.names, *(f"sigma_{n}" for n in self.names)])
            for k, (t, regime) in enumerate(zip(self._t, self.regime)):
                cells = [("" if np.isnan(x) else f"{x:.9g}") for x in (*values[k], *sigma[k])]
                writer.writerow([f"{t:.6f}", regime, *cells])

    def last(self):
        """(t, regime, values, sigma) of the last step; values and sigma as flat-name dicts in report units."""
        values, sigma = flat_dicts(self.nominal.to_report(self._p[-1]), self._s[-1] * self.nominal.report_scale(len(self.names)),
                                   self.separable)
        return self._t[-1], "still" if self._still[-1] else "oscillation", values, sigma
