"""The live filter's snapshots, gathered in the GUI thread for the estimate plots (Qt-free)."""
from __future__ import annotations

import numpy as np

from .presentation import DISPLAYED


class EstimateHistory:
    def __init__(self):
        self.version = 0  # bumps on every change (never resets), so the redraw timer skips idle frames
        self.clear()

    def clear(self) -> None:
        self._t: list[float] = []
        self._values: list[list[float]] = []
        self._sigma: list[list[float]] = []
        self._regimes: list[str] = []
        self.version += 1

    def add(self, snapshot) -> None:
        """A DynamicSnapshot: t_s, regime, values and sigma dicts by flat name (None: not estimated)."""
        self._t.append(float(snapshot.t_s))
        self._values.append([_nan(snapshot.values.get(n)) for n in DISPLAYED])
        self._sigma.append([_nan(snapshot.sigma.get(n)) for n in DISPLAYED])
        self._regimes.append(str(snapshot.regime))
        self.version += 1

    def __len__(self) -> int:
        return len(self._t)

    def arrays(self):
        """t (k,), names (p), values (k, p), sigma (k, p); NaN where not estimated."""
        p = len(DISPLAYED)
        return (np.array(self._t), list(DISPLAYED), np.array(self._values).reshape(-1, p),
                np.array(self._sigma).reshape(-1, p))

    def regime_spans(self) -> list[tuple[float, float, str]]:
        """(start, end, "I" | "II") spans: still is regime I, oscillation regime II."""
        spans = []
        for t, regime in zip(self._t, self._regimes):
            name = "I" if regime == "still" else "II"
            if spans and spans[-1][2] == name:
                spans[-1] = (spans[-1][0], t, name)
            else:
                start = spans[-1][1] if spans else 0.0
                spans.append((start, t, name))
        return spans


def _nan(value) -> float:
    return np.nan if value is None else float(value)
