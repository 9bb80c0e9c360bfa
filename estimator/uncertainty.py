"""Uncertainty as a calibration lab states it (METHOD.md section 10).

Each parameter's combined standard uncertainty u is the root sum of squares of its type A
part (the data's scatter, from the fit) and of each type-B source (what the data cannot
show: the stand's levelling and angle-sensor errors for the static method) times its
sensitivity. The budget keeps the parts, so a certificate can list them; a result's
`sigma` is u. Units are the result's (mV/g, mV, arcmin, 1/g, mm) per parameter and arcmin
for the sources.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from .errors import InputError
from .model import ARCMIN, LevelCheck

DEFAULT_COVERAGE_K = 2.0   # ISO/IEC 17025 habit: U = 2u, about 95 %
TABLE2_LEVELLING_ARCMIN = 2.0
TABLE2_ANGLE_SENSOR_ARCMIN = 2.0


class UncertaintyInputError(InputError):
    """A stand accuracy or budget that cannot be used; the message names the key."""


def _positive(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise UncertaintyInputError(f"{where} must be a non-negative number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class StandAccuracy:
    """What the stand's spec sheet promises, 1-sigma in arcmin (the run sidecar's `stand_accuracy`)."""

    levelling_sigma_arcmin: float = TABLE2_LEVELLING_ARCMIN
    angle_sensor_sigma_arcmin: float = TABLE2_ANGLE_SENSOR_ARCMIN
    stated: bool = False   # False: Table 2's defaults, the sidecar said nothing
    # Each angle sensor's zero offset, one error at every position; None: the per-reading sigma.
    angle_zero_sigma_arcmin: float | None = None

    @classmethod
    def from_json(cls, doc: Any) -> StandAccuracy:
        """From the sidecar's `stand_accuracy` object; None: Table 2's defaults."""
        if doc is None:
            return cls()
        if not isinstance(doc, dict):
            raise UncertaintyInputError("the sidecar's 'stand_accuracy' must be an object")
        zero = doc.get("angle_zero_sigma_arcmin")
        return cls(_positive(doc.get("levelling_sigma_arcmin", TABLE2_LEVELLING_ARCMIN),
                             "stand_accuracy.levelling_sigma_arcmin"),
                   _positive(doc.get("angle_sensor_sigma_arcmin", TABLE2_ANGLE_SENSOR_ARCMIN),
                             "stand_accuracy.angle_sensor_sigma_arcmin"), True,
                   None if zero is None else _positive(zero, "stand_accuracy.angle_zero_sigma_arcmin"))

    @property
    def angle_zero_arcmin(self) -> float:
        """The zeros' sigma the budget takes: the stated one, else the per-reading one (METHOD.md section 10)."""
        return self.angle_sensor_sigma_arcmin if self.angle_zero_sigma_arcmin is None else self.angle_zero_sigma_arcmin

    def contradicted_by(self, level_check: LevelCheck | None) -> float | None:
        """The level reading |dpsi - dlambda2| (arcmin) when it exceeds the spread the spec gives it, else None.
        The reading holds the platter sensor's zero as well as the levelling, so the spread is their root sum
        of squares. A stand found misleveled beyond its spec is not within it: the reading bounds the levelling then."""
        if level_check is None:
            return None
        reading = abs(level_check.delta_psi_minus_delta_lambda2_arcmin)
        return reading if reading > math.hypot(self.levelling_sigma_arcmin, self.angle_zero_arcmin) else None

    def to_json(self) -> dict[str, Any]:
        doc = {"levelling_sigma_arcmin": self.levelling_sigma_arcmin,
               "angle_sensor_sigma_arcmin": self.angle_sensor_sigma_arcmin}
        if self.angle_zero_sigma_arcmin is not None:
            doc["angle_zero_sigma_arcmin"] = self.angle_zero_sigma_arcmin
        return doc

    @property
    def levelling_rad(self) -> float:
        return self.levelling_sigma_arcmin * ARCMIN

    @property
    def angle_sensor_rad(self) -> float:
        return self.angle_sensor_sigma_arcmin * ARCMIN


@dataclass(frozen=True)
class TypeBSource:
    """One source's share: its 1-sigma (arcmin) and the parameter's sensitivity to it
    (parameter unit per arcmin; for a source with many inputs, such as each position's
    angle readings, the root sum of squares of their sensitivities). A source in another
    unit (the biases' thermal slope, mg/degC) names it: sigma_arcmin then holds the sigma in
    that unit, and its JSON says so (sigma, unit, sensitivity_per_unit)."""

    source: str
    sigma_arcmin: float
    sensitivity: float
    unit: str = "arcmin"

    @property
    def contribution(self) -> float:
        return abs(self.sensitivity) * self.sigma_arcmin

    def to_json(self) -> dict[str, Any]:
        if self.unit == "arcmin":
            return {"source": self.source, "sigma_arcmin": self.sigma_arcmin,
                    "sensitivity_per_arcmin": self.sensitivity, "contribution": self.contribution}
        return {"source": self.source, "sigma": self.sigma_arcmin, "unit": self.unit,
                "sensitivity_per_unit": self.sensitivity, "contribution": self.contribution}

    @classmethod
    def from_json(cls, doc: Any, where: str) -> TypeBSource:
        if not isinstance(doc, dict) or not isinstance(doc.get("source"), str):
            raise UncertaintyInputError(f"{where}: a type-B source must be an object with a 'source' name")
        unit = doc.get("unit", "arcmin")
        if not isinstance(unit, str):
            raise UncertaintyInputError(f"{where}.unit must be a string, got {unit!r}")
        sigma, sensitivity = ("sigma_arcmin", "sensitivity_per_arcmin") if unit == "arcmin" else (
            "sigma", "sensitivity_per_unit")
        return cls(doc["source"], _positive(doc.get(sigma), f"{where}.{sigma}"),
                   float(_finite(doc.get(sensitivity), f"{where}.{sensitivity}")), unit)


def _finite(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UncertaintyInputError(f"{where} must be a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class ParameterUncertainty:
    """One parameter's budget: type A and the type-B sources, in the parameter's unit."""

    type_a: float
    type_b: tuple[TypeBSource, ...] = ()
    # 2 sum_{i<j} c_i c_j cov_ij of correlated sources (the dynamic run's stand errors), unit^2.
    correlation_variance: float = 0.0

    @property
    def combined(self) -> float:
        """u: the root sum of squares of every part (GUM eq. 13 with the correlations)."""
        return math.sqrt(max(0.0, self.type_a**2 + sum(s.contribution**2 for s in self.type_b)
                             + self.correlation_variance))

    def to_json(self) -> dict[str, Any]:
        return {"type_a": self.type_a, "type_b": [s.to_json() for s in self.type_b],
                "correlation_variance": self.correlation_variance, "combined": self.combined}

    @classmethod
    def from_json(cls, doc: Any, where: str) -> ParameterUncertainty:
        if not isinstance(doc, dict) or not isinstance(doc.get("type_b", []), list):
            raise UncertaintyInputError(f"{where}: must be an object with 'type_a' and a list 'type_b'")
        return cls(_positive(doc.get("type_a"), f"{where}.type_a"),
                   tuple(TypeBSource.from_json(s, f"{where}.type_b[{k}]") for k, s in enumerate(doc.get("type_b", []))),
                   _finite(doc.get("correlation_variance", 0.0), f"{where}.correlation_variance"))


@dataclass(frozen=True)
class UncertaintyBudget:
    """Per flat parameter name (K_x, W0_y, gamma_y, ...) its parts; `note` says what applies."""

    parameters: dict[str, ParameterUncertainty]
    note: str = ""

    def combined(self) -> dict[str, float]:
        return {name: p.combined for name, p in self.parameters.items()}

    def sources(self) -> list[str]:
        return list(dict.fromkeys(s.source for p in self.parameters.values() for s in p.type_b))

    def to_json(self) -> dict[str, Any]:
        return {"note": self.note, "parameters": {n: p.to_json() for n, p in self.parameters.items()}}

    @classmethod
    def from_json(cls, doc: Any, where: str = "uncertainty_budget") -> UncertaintyBudget:
        if not isinstance(doc, dict) or not isinstance(doc.get("parameters"), dict):
            raise UncertaintyInputError(f"{where}: must be an object with 'parameters'")
        return cls({str(n): ParameterUncertainty.from_json(p, f"{where}.parameters.{n}")
                    for n, p in doc["parameters"].items()}, str(doc.get("note", "")))

    @classmethod
    def type_a_only(cls, sigmas: Mapping[str, float | None], note: str) -> UncertaintyBudget:
        """A budget whose every part is the fit's own (scalar and dynamic methods)."""
        return cls({n: ParameterUncertainty(float(s)) for n, s in sigmas.items() if s is not None}, note)

    def rows(self, units: dict[str, str] | None = None) -> list[list[str]]:
        """Header plus a row per parameter: type A, each source's sensitivity x sigma, u."""
        sources = self.sources()
        unit_of = {s.source: s.unit for p in self.parameters.values() for s in p.type_b}
        rows = [["parameter", "unit", "type A", *(f"{s} (sens. /{unit_of[s]})" for s in sources), "u combined"]]
        for name, p in self.parameters.items():
            by_source = {s.source: s for s in p.type_b}
            cells = [name, (units or {}).get(name, ""), f"{p.type_a:.3g}"]
            for source in sources:
                s = by_source.get(source)
                cells.append("-" if s is None else f"{s.contribution:.3g} ({s.sensitivity:.3g})")
            cells.append(f"{p.combined:.3g}")
            rows.append(cells)
        return rows
