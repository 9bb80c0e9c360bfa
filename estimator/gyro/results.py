"""The gyro result format `gyro-triad-result/1` (METHOD.md section 11): one file per gyro calibration.

Kg in output units per deg/s, B in output units, the misalignment angles in arcmin, Gs in
(deg/s)/g or null. `sigma` holds the same keys as the combined standard uncertainty u;
`uncertainty_budget` its parts per flat parameter name (Kg_x, B_y, alpha_x, Gs_xy, ...).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..jsonfile import read_json, write_json
from ..model import AXES, MISALIGNMENT_NAMES
from .model import GyroParams

GYRO_RESULT_FORMAT = "gyro-triad-result/1"
GS_NAMES = tuple(f"Gs_{a}{b}" for a in AXES for b in AXES)


class GyroResultError(InputError):
    """A gyro result file that cannot be read; the message names the file and the key."""


def flat(params: GyroParams) -> dict[str, float]:
    """Every parameter by its flat name; Gs's only where it is modelled."""
    values = {f"Kg_{a}": float(k) for a, k in zip(AXES, params.Kg)}
    values.update({f"B_{a}": float(b) for a, b in zip(AXES, params.B)})
    values.update(params.angles_arcmin)
    if params.Gs is not None:
        values.update(zip(GS_NAMES, (float(g) for g in params.Gs.ravel())))
    return values


def from_flat(values: dict[str, float], with_gs: bool) -> GyroParams:
    return GyroParams(Kg=np.array([values[f"Kg_{a}"] for a in AXES]), B=np.array([values[f"B_{a}"] for a in AXES]),
                      angles_arcmin={n: values[n] for n in MISALIGNMENT_NAMES},
                      Gs=np.reshape([values[n] for n in GS_NAMES], (3, 3)) if with_gs else None)


@dataclass(frozen=True)
class TypeB:
    """One type-B source of a parameter: its 1-sigma in its own unit and the parameter's sensitivity to it."""

    source: str
    sigma: float
    unit: str
    sensitivity: float

    @property
    def contribution(self) -> float:
        return abs(self.sensitivity) * self.sigma

    def to_json(self) -> dict[str, Any]:
        return {"source": self.source, "sigma": self.sigma, "unit": self.unit,
                "sensitivity": self.sensitivity, "contribution": self.contribution}


@dataclass(frozen=True)
class GyroUncertainty:
    type_a: float
    type_b: tuple[TypeB, ...] = ()

    @property
    def combined(self) -> float:
        return math.sqrt(self.type_a**2 + sum(s.contribution**2 for s in self.type_b))

    def to_json(self) -> dict[str, Any]:
        return {"type_a": self.type_a, "type_b": [s.to_json() for s in self.type_b], "combined": self.combined}


@dataclass(frozen=True)
class GyroResult:
    method: str
    params: GyroParams
    budget: dict[str, GyroUncertainty]   # per flat name
    output_unit: str = "mV"
    note: str = ""
    duration_s: float = 0.0
    samples: int = 0

    def sigma(self) -> GyroParams:
        """u of every parameter, in the parameters' own shape."""
        return from_flat({n: u.combined for n, u in self.budget.items()}, self.params.Gs is not None)

    def to_json(self) -> dict[str, Any]:
        return {"format": GYRO_RESULT_FORMAT, "method": self.method, "output_unit": self.output_unit,
                **self.params.to_json(), "sigma": self.sigma().to_json(),
                "uncertainty_budget": {"note": self.note,
                                       "parameters": {n: u.to_json() for n, u in self.budget.items()}},
                "duration_s": self.duration_s, "samples": self.samples}

    @classmethod
    def from_json(cls, doc: Any, where: str) -> GyroResult:
        if not isinstance(doc, dict) or doc.get("format") != GYRO_RESULT_FORMAT:
            found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
            raise GyroResultError(f"{where}: key 'format' is {found!r}, expected {GYRO_RESULT_FORMAT!r}")
        try:
            params = _unshaped(doc)
            budget_doc = doc["uncertainty_budget"]
            budget = {n: GyroUncertainty(float(u["type_a"]), tuple(
                TypeB(str(s["source"]), float(s["sigma"]), str(s["unit"]), float(s["sensitivity"]))
                for s in u["type_b"])) for n, u in budget_doc["parameters"].items()}
            result = cls(str(doc["method"]), params, budget, str(doc.get("output_unit", "mV")),
                         str(budget_doc.get("note", "")), float(doc["duration_s"]), int(doc["samples"]))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise GyroResultError(f"{where}: not a gyro result ({type(exc).__name__}: {exc}); "
                                  "write it again with triadcal") from None
        if set(result.budget) != set(flat(params)):
            raise GyroResultError(f"{where}: its uncertainty_budget does not name every parameter")
        return result

    def save(self, path: str | Path) -> Path:
        return write_json(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> GyroResult:
        return cls.from_json(read_json(path, GyroResultError), str(path))


def _unshaped(doc: dict[str, Any]) -> GyroParams:
    gs = doc["g_sensitivity_dps_per_g"]
    return GyroParams(Kg=np.array(doc["Kg"], dtype=float), B=np.array(doc["B"], dtype=float),
                      angles_arcmin={n: float(doc["misalignment_arcmin"][n]) for n in MISALIGNMENT_NAMES},
                      Gs=None if gs is None else np.array(gs, dtype=float))
