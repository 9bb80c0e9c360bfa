"""The estimate track of a dynamic calibration: value and 1-sigma per filter step, and its CSV.

One class for both ends: the calibrator appends every filter step, the app gathers the
snapshots it is sent (for the seed's Figs. 6-11 live), and the file is written and read here.
A pass that needs no track (the refinement, a run of hours) keeps only its last step
(LatestStep), or streams every step to the file as it comes (TrackCsvWriter): at 100 steps
a second a kept track grows by about 57 kB a second of run.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import IO, Protocol

import numpy as np

from ..atomic import atomic_open
from ..results import ResultFileError

Flat = dict[str, float | None]
TRACK_COLUMNS = ("t_s", "regime")  # the file's first two columns, then <names>, sigma_<names>


class Regime(StrEnum):
    """The seed's regimes: I while the platter stands still, II while it oscillates."""

    STILL = "still"
    OSCILLATION = "oscillation"

    @property
    def numeral(self) -> str:
        return "I" if self is Regime.STILL else "II"


class Snapshot(Protocol):
    """What a filter step reports (DynamicSnapshot): flat-name dicts in report units, None where not estimated."""

    t_s: float
    regime: Regime
    values: Flat
    sigma: Flat


class StepLog(Protocol):
    """Where a calibrator puts its filter steps: all of them (EstimateTrack) or the last one."""

    names: tuple[str, ...]

    def append(self, t_s: float, regime: Regime, values: np.ndarray, sigma: np.ndarray) -> None: ...

    def __len__(self) -> int: ...

    def last(self) -> tuple[float, Regime, Flat, Flat]: ...


class LatestStep:
    """The number of steps and the last one: what a pass needs that keeps no track."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.names = names
        self.steps = 0
        self._last: tuple[float, Regime, np.ndarray, np.ndarray] | None = None

    def append(self, t_s: float, regime: Regime, values: np.ndarray, sigma: np.ndarray) -> None:
        self._last = (float(t_s), regime, np.array(values, dtype=float), np.array(sigma, dtype=float))
        self.steps += 1

    def __len__(self) -> int:
        return self.steps

    def last(self) -> tuple[float, Regime, Flat, Flat]:
        if self._last is None:
            raise IndexError("no filter step yet")
        t, regime, values, sigma = self._last
        return t, regime, _flat(self.names, values), _flat(self.names, sigma)


class TrackCsvWriter(LatestStep):
    """Every step written to `out` (a text file opened with newline="") as it comes: the track's
    CSV (EstimateTrack.to_csv) with none of it kept in memory."""

    def __init__(self, out: IO[str], names: tuple[str, ...]) -> None:
        super().__init__(names)
        self._writer = csv.writer(out)
        self._writer.writerow(_csv_header(names))

    def append(self, t_s: float, regime: Regime, values: np.ndarray, sigma: np.ndarray) -> None:
        super().append(t_s, regime, values, sigma)
        self._writer.writerow(_csv_row(t_s, regime, values, sigma))


@dataclass(eq=False)
class EstimateTrack:
    """Value and 1-sigma of `names` per step in report units; NaN where a parameter is not estimated."""

    names: tuple[str, ...]
    version: int = 0   # bumps on every change (never resets), so a redraw timer skips idle frames
    _t: list[float] = field(default_factory=list)
    _regimes: list[Regime] = field(default_factory=list)
    _values: list[np.ndarray] = field(default_factory=list)
    _sigma: list[np.ndarray] = field(default_factory=list)

    def append(self, t_s: float, regime: Regime, values: np.ndarray, sigma: np.ndarray) -> None:
        self._t.append(float(t_s))
        self._regimes.append(regime)
        self._values.append(np.asarray(values, dtype=float))
        self._sigma.append(np.asarray(sigma, dtype=float))
        self.version += 1

    def add(self, snapshot: Snapshot) -> None:
        """A snapshot's values of this track's names."""
        self.append(snapshot.t_s, Regime(snapshot.regime), _row(snapshot.values, self.names),
                    _row(snapshot.sigma, self.names))

    def clear(self) -> None:
        self._t, self._regimes, self._values, self._sigma = [], [], [], []
        self.version += 1

    def __len__(self) -> int:
        return len(self._t)

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self._t)

    @property
    def regimes(self) -> list[Regime]:
        return list(self._regimes)

    @property
    def values(self) -> np.ndarray:
        """(k, p) in report units."""
        return np.reshape(self._values, (-1, len(self.names)))

    @property
    def sigma(self) -> np.ndarray:
        return np.reshape(self._sigma, (-1, len(self.names)))

    def arrays(self) -> tuple[np.ndarray, list[str], np.ndarray, np.ndarray]:
        """t (k,), names (p), values (k, p), sigma (k, p)."""
        return self.t, list(self.names), self.values, self.sigma

    def last(self) -> tuple[float, Regime, Flat, Flat]:
        """(t, regime, values, sigma) of the last step; values and sigma as flat-name dicts,
        None where not estimated."""
        return self._t[-1], self._regimes[-1], _flat(self.names, self._values[-1]), _flat(self.names, self._sigma[-1])

    def regime_spans(self) -> list[tuple[float, float, str]]:
        """(start, end, "I" | "II") spans of consecutive steps in one regime."""
        spans: list[tuple[float, float, str]] = []
        for t, regime in zip(self._t, self._regimes):
            if spans and spans[-1][2] == regime.numeral:
                spans[-1] = (spans[-1][0], t, regime.numeral)
            else:
                spans.append((spans[-1][1] if spans else 0.0, t, regime.numeral))
        return spans

    # --- the file: t_s, regime, <names>, sigma_<names>; an empty cell where not estimated ---------------
    def to_csv(self, path: str | Path) -> None:
        with atomic_open(path, newline="") as out:
            writer = TrackCsvWriter(out, self.names)
            for step in zip(self._t, self._regimes, self._values, self._sigma):
                writer.append(*step)

    @classmethod
    def from_csv(cls, path: str | Path) -> EstimateTrack:
        """A file `to_csv` wrote (a parameter without a sigma column gets NaN sigmas)."""
        path = Path(path)
        if not path.exists():
            raise ResultFileError(f"{path}: no such file")
        with open(path, newline="") as src:
            reader = csv.reader(src)
            header = next(reader, None)
            if not header or tuple(header[:2]) != TRACK_COLUMNS:
                raise ResultFileError(f"{path.name}: row 1 (header): expected t_s,regime,<parameters>,sigma_<...>")
            rows = list(reader)
        if not rows:
            raise ResultFileError(f"{path.name}: no filter steps after the header")
        names = tuple(h for h in header[2:] if not h.startswith("sigma_"))
        column = {h: k for k, h in enumerate(header)}
        try:
            table = np.array([[float(c) if c != "" else np.nan for c in r[2:]] for r in rows])
            regimes = [Regime(r[1]) for r in rows]
        except ValueError as exc:
            raise ResultFileError(f"{path.name}: a cell is not a number or a regime ({exc})") from None
        if table.shape[1] != len(header) - 2:
            raise ResultFileError(f"{path.name}: rows have {table.shape[1] + 2} cells, the header {len(header)}")
        nan = np.full(len(rows), np.nan)
        values = np.stack([table[:, column[n] - 2] for n in names], axis=1)
        sigma = np.stack([table[:, column[f"sigma_{n}"] - 2] if f"sigma_{n}" in column else nan for n in names], axis=1)
        track = cls(names)
        for k, r in enumerate(rows):
            track.append(float(r[0]), regimes[k], values[k], sigma[k])
        return track


def _csv_header(names: tuple[str, ...]) -> list[str]:
    return [*TRACK_COLUMNS, *names, *(f"sigma_{n}" for n in names)]


def _csv_row(t_s: float, regime: Regime, values: np.ndarray, sigma: np.ndarray) -> list[str]:
    cells = [("" if np.isnan(x) else f"{x:.9g}") for x in (*values, *sigma)]
    return [f"{t_s:.6f}", regime.value, *cells]


def _row(flat: Flat, names: tuple[str, ...]) -> np.ndarray:
    return np.array([_nan_if_none(flat.get(n)) for n in names])


def _nan_if_none(value: float | None) -> float:
    return np.nan if value is None else float(value)


def _flat(names: tuple[str, ...], row: np.ndarray) -> Flat:
    # tolist() and x != x (NaN): a live snapshot per chunk per module, where np.isnan per cell showed.
    return {n: None if x != x else x for n, x in zip(names, row.tolist())}
