"""Calibration results: typed, unit-tagged, and round-tripping through the JSON of
METHOD.md section 8. A value a method cannot observe is None (JSON null), never a number.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np

from .cal_bounds import calibration_problem
from .errors import InputError
from .jsonfile import read_json, write_json
from .methods import METHODS, RESULT_METHODS
from .model import ARCMIN, AXES, MISALIGNMENT_NAMES, StandErrors, TriadParams
from .nominal import Nominal, as_triple
from .uncertainty import UncertaintyBudget, UncertaintyInputError

RESULT_FORMAT = "accel-triad-result/1"
STAND_KEYS = ("delta_psi_arcmin", "delta_theta_c_arcmin", "delta_lambda2_arcmin")
TIMING_KEYS = ("offset_ms", "drift_ppm")   # the two clocks of METHOD.md section 9
# The biases' thermal slopes (output unit per degC), where a run's temperature showed them;
# absent in results of runs without one (docs/dynamic.md, the thermal term).
THERMAL_KEYS = ("k_T_x", "k_T_y", "k_T_z")

Number = float | None


class ResultFileError(InputError):
    """A result file that cannot be read; the message names the file and the key."""


@dataclass(frozen=True)
class ParameterSet:
    """One full set of the model's parameters in report units (mV/g, mV, arcmin, 1/g, mm)."""

    K_mV_per_g: tuple[Number, ...]
    W0_mV: tuple[Number, ...]
    misalignment_arcmin: Mapping[str, Number]
    nonlinearity_per_g: tuple[tuple[Number, ...], ...] | None = None
    stand: dict[str, Number] | None = None
    delta_R_mm: tuple[Number, ...] | None = None
    timing: dict[str, Number] | None = None
    thermal: dict[str, Number] | None = None

    def flat(self) -> dict[str, Number]:
        """Every scalar by a short name: K_x, W0_y, alpha_x, K_xy, delta_psi, dR_z, ..."""
        out: dict[str, Number] = {}
        for i, axis in enumerate(AXES):
            out[f"K_{axis}"] = self.K_mV_per_g[i]
        for i, axis in enumerate(AXES):
            out[f"W0_{axis}"] = self.W0_mV[i]
        for name in MISALIGNMENT_NAMES:
            out[name] = self.misalignment_arcmin.get(name)
        if self.nonlinearity_per_g is not None:
            for i, a in enumerate(AXES):
                for j, b in enumerate(AXES):
                    out[f"K_{a}{b}"] = self.nonlinearity_per_g[i][j]
        if self.stand is not None:
            for key in STAND_KEYS:
                out[key.removesuffix("_arcmin")] = self.stand.get(key)
        if self.delta_R_mm is not None:
            for i, axis in enumerate(AXES):
                out[f"dR_{axis}"] = self.delta_R_mm[i]
        if self.timing is not None:
            for key in TIMING_KEYS:
                out[key] = self.timing.get(key)
        if self.thermal is not None:
            for key in THERMAL_KEYS:
                out[key] = self.thermal.get(key)
        return out

    def with_flat(self, updates: dict[str, float]) -> ParameterSet:
        """A copy with the named scalars (flat names, see flat) replaced."""
        def pick(name: str, old: Number) -> Number:
            return updates.get(name, old)
        nl = self.nonlinearity_per_g
        return ParameterSet(
            K_mV_per_g=tuple(pick(f"K_{a}", v) for a, v in zip(AXES, self.K_mV_per_g)),
            W0_mV=tuple(pick(f"W0_{a}", v) for a, v in zip(AXES, self.W0_mV)),
            misalignment_arcmin={n: pick(n, v) for n, v in self.misalignment_arcmin.items()},
            nonlinearity_per_g=None if nl is None else tuple(
                tuple(pick(f"K_{a}{b}", v) for b, v in zip(AXES, row)) for a, row in zip(AXES, nl)),
            stand=None if self.stand is None else {
                k: pick(k.removesuffix("_arcmin"), v) for k, v in self.stand.items()},
            delta_R_mm=None if self.delta_R_mm is None else tuple(
                pick(f"dR_{a}", v) for a, v in zip(AXES, self.delta_R_mm)),
            timing=None if self.timing is None else {k: pick(k, v) for k, v in self.timing.items()},
            thermal=None if self.thermal is None else {k: pick(k, v) for k, v in self.thermal.items()})

    def to_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "K_mV_per_g": list(self.K_mV_per_g),
            "W0_mV": list(self.W0_mV),
            "misalignment_arcmin": {name: self.misalignment_arcmin.get(name) for name in MISALIGNMENT_NAMES},
            "nonlinearity_per_g": (None if self.nonlinearity_per_g is None
                                   else [list(r) for r in self.nonlinearity_per_g]),
            "stand": None if self.stand is None else {k: self.stand.get(k) for k in STAND_KEYS},
            "delta_R_mm": None if self.delta_R_mm is None else list(self.delta_R_mm),
            "timing": None if self.timing is None else {k: self.timing.get(k) for k in TIMING_KEYS},
        }
        if self.thermal is not None:   # only then: a result without it reads as before
            doc["thermal"] = {k: self.thermal.get(k) for k in THERMAL_KEYS}
        return doc

    @classmethod
    def from_json(cls, doc: dict[str, Any], where: str) -> ParameterSet:
        @overload
        def triple(key: str, optional: Literal[False] = ...) -> tuple[Number, ...]: ...
        @overload
        def triple(key: str, optional: bool) -> tuple[Number, ...] | None: ...
        def triple(key: str, optional: bool = False) -> tuple[Number, ...] | None:
            value = doc.get(key)
            if value is None and optional:
                return None
            if not isinstance(value, list) or len(value) != 3:
                raise ResultFileError(f"{where}: key '{key}' must be a list of three numbers or nulls")
            return tuple(_number(v, f"{where}: key '{key}'") for v in value)

        mis = doc.get("misalignment_arcmin")
        if not isinstance(mis, dict):
            raise ResultFileError(f"{where}: key 'misalignment_arcmin' must be an object")
        nl = doc.get("nonlinearity_per_g")
        if nl is not None:
            if not (isinstance(nl, list) and len(nl) == 3 and all(isinstance(r, list) and len(r) == 3 for r in nl)):
                raise ResultFileError(f"{where}: key 'nonlinearity_per_g' must be a 3x3 list or null")
            nl = tuple(tuple(_number(v, f"{where}: key 'nonlinearity_per_g'") for v in r) for r in nl)
        stand = doc.get("stand")
        if stand is not None:
            if not isinstance(stand, dict):
                raise ResultFileError(f"{where}: key 'stand' must be an object or null")
            stand = {k: _number(stand.get(k), f"{where}: key 'stand.{k}'") for k in STAND_KEYS}
        timing = doc.get("timing")   # absent in results written before METHOD.md section 9
        if timing is not None:
            if not isinstance(timing, dict):
                raise ResultFileError(f"{where}: key 'timing' must be an object or null")
            timing = {k: _number(timing.get(k), f"{where}: key 'timing.{k}'") for k in TIMING_KEYS}
        thermal = doc.get("thermal")
        if thermal is not None:
            if not isinstance(thermal, dict):
                raise ResultFileError(f"{where}: key 'thermal' must be an object or null")
            thermal = {k: _number(thermal.get(k), f"{where}: key 'thermal.{k}'") for k in THERMAL_KEYS}
        return cls(
            K_mV_per_g=triple("K_mV_per_g"),
            W0_mV=triple("W0_mV"),
            misalignment_arcmin={n: _number(mis.get(n), f"{where}: key 'misalignment_arcmin.{n}'")
                                 for n in MISALIGNMENT_NAMES},
            nonlinearity_per_g=nl,
            stand=stand,
            delta_R_mm=triple("delta_R_mm", optional=True),
            timing=timing,
            thermal=thermal,
        )


def _number(value: object, where: str) -> Number:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ResultFileError(f"{where}: {value!r} is not a finite number or null")
    return float(value)


@dataclass(frozen=True)
class CalibrationResult:
    method: str
    values: ParameterSet
    sigma: ParameterSet | None
    duration_s: float
    samples: int
    notes: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)
    # How sigma (the combined standard uncertainty u) is made up; None in results written before it.
    uncertainty_budget: UncertaintyBudget | None = None

    def __post_init__(self) -> None:
        if self.method not in RESULT_METHODS:
            raise ValueError(f"unknown method {self.method!r}; expected one of {RESULT_METHODS}")

    def flat(self) -> dict[str, Number]:
        return self.values.flat()

    def flat_sigma(self) -> dict[str, Number]:
        if self.sigma is None:
            return {k: None for k in self.values.flat()}
        return self.sigma.flat()

    def to_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = {"format": RESULT_FORMAT, "method": self.method}
        doc.update(self.values.to_json())
        doc["sigma"] = None if self.sigma is None else self.sigma.to_json()
        doc["duration_s"] = self.duration_s
        doc["samples"] = self.samples
        if self.notes:
            doc["notes"] = list(self.notes)
        if self.uncertainty_budget is not None:
            doc["uncertainty_budget"] = self.uncertainty_budget.to_json()
        doc.update({k: v for k, v in self.extra.items() if k not in doc})
        return doc

    @classmethod
    def from_json(cls, doc: dict[str, Any], where: str = "result") -> CalibrationResult:
        if not isinstance(doc, dict):
            raise ResultFileError(f"{where}: a result must be a JSON object")
        if doc.get("format") != RESULT_FORMAT:
            raise ResultFileError(f"{where}: key 'format' is {doc.get('format')!r}, expected {RESULT_FORMAT!r}")
        if doc.get("method") not in RESULT_METHODS:
            raise ResultFileError(f"{where}: key 'method' is {doc.get('method')!r}, expected one of {RESULT_METHODS}")
        sigma = doc.get("sigma")
        if sigma is not None and not isinstance(sigma, dict):
            raise ResultFileError(f"{where}: key 'sigma' must be an object or null")
        known = {"format", "method", "K_mV_per_g", "W0_mV", "misalignment_arcmin", "nonlinearity_per_g",
                 "stand", "delta_R_mm", "timing", "thermal", "sigma", "duration_s", "samples", "notes",
                 "uncertainty_budget"}
        duration = _number(doc.get("duration_s", 0.0), f"{where}: key 'duration_s'")
        samples = doc.get("samples", 0)
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
            raise ResultFileError(f"{where}: key 'samples' must be a non-negative whole number")
        budget = doc.get("uncertainty_budget")
        try:
            budget = None if budget is None else UncertaintyBudget.from_json(budget, f"{where}: uncertainty_budget")
        except UncertaintyInputError as exc:
            raise ResultFileError(str(exc)) from None
        notes = doc.get("notes", [])
        if not isinstance(notes, list) or not all(isinstance(n, str) for n in notes):
            raise ResultFileError(f"{where}: key 'notes' must be a list of strings, got {notes!r:.60}")
        values = ParameterSet.from_json(doc, where)
        zero = [axis for axis, k in zip(AXES, values.K_mV_per_g) if k == 0]
        if zero:
            raise ResultFileError(f"{where}: key 'K_mV_per_g': the scale factor of axis {', '.join(zero)} is zero")
        sigmas = None if sigma is None else ParameterSet.from_json(sigma, f"{where}: sigma")
        negative = [] if sigmas is None else [n for n, s in sigmas.flat().items() if s is not None and s < 0]
        if negative:
            raise ResultFileError(f"{where}: key 'sigma': {', '.join(negative)} negative; a sigma is >= 0")
        result = cls(
            method=doc["method"],
            values=values,
            sigma=sigmas,
            duration_s=duration or 0.0,
            samples=samples,
            notes=tuple(notes),
            extra={k: v for k, v in doc.items() if k not in known},
            uncertainty_budget=budget,
        )
        # A result of a method that makes calibrations is held to a triad's bounds, as the calibration is.
        makes_calibrations = METHODS[result.method].calibration_rank is not None
        problem = calibration_problem(values, result.nominal()) if makes_calibrations else None
        if problem is not None:
            raise ResultFileError(f"{where}: {problem}")
        return result

    def nominal(self) -> Nominal | None:
        """The nominal its method read the run against (see nominal_extra); None where it carries none."""
        doc = self.extra.get("nominal")
        if not isinstance(doc, dict):
            return None
        try:
            return Nominal(as_triple(doc["K"]), as_triple(doc["W0"]), str(self.extra.get("output_unit", "mV")))
        except (KeyError, TypeError, ValueError):
            return None

    def save(self, path: str | Path) -> None:
        write_json(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> CalibrationResult:
        return cls.from_json(read_json(path, ResultFileError), Path(path).name)

    def triad(self) -> TriadParams:
        """The estimated sensor model, with unobservable angles taken as zero."""
        v = self.values
        if any(x is None for x in (*v.K_mV_per_g, *v.W0_mV)):
            raise ValueError("this result has no scale factor or bias for every axis")
        angles = {n: (v.misalignment_arcmin.get(n) or 0.0) * ARCMIN for n in MISALIGNMENT_NAMES}
        nl = np.zeros((3, 3)) if v.nonlinearity_per_g is None else np.array(
            [[x or 0.0 for x in row] for row in v.nonlinearity_per_g])
        return TriadParams(K=np.array(v.K_mV_per_g), W0=np.array(v.W0_mV), nonlinearity=nl).with_misalignment(angles)


def nominal_extra(nominal: Nominal) -> dict[str, Any]:
    """What a result carries in its extra keys so that its tables can show deviations later."""
    return {"nominal": {"K": list(nominal.K), "W0": list(nominal.W0)}, "output_unit": nominal.output_unit}


def parameter_set_from_model(triad: TriadParams, stand: StandErrors | None = None,
                             delta_R_m: Iterable[float] | None = None, with_nonlinearity: bool = True,
                             timing: tuple[float, float] | None = None) -> ParameterSet:
    """Report units from the model's SI/rad units; `timing` is (offset_ms, drift_ppm)."""
    return ParameterSet(
        K_mV_per_g=tuple(float(k) for k in triad.K),
        W0_mV=tuple(float(w) for w in triad.W0),
        misalignment_arcmin={n: float(getattr(triad, n)) / ARCMIN for n in MISALIGNMENT_NAMES},
        nonlinearity_per_g=(tuple(tuple(float(x) for x in row) for row in triad.nonlinearity)
                            if with_nonlinearity else None),
        stand=None if stand is None else {
            "delta_psi_arcmin": stand.dpsi / ARCMIN,
            "delta_theta_c_arcmin": stand.dtheta_c / ARCMIN,
            "delta_lambda2_arcmin": stand.dlambda2 / ARCMIN,
        },
        delta_R_mm=None if delta_R_m is None else tuple(float(x) * 1e3 for x in delta_R_m),
        timing=None if timing is None else dict(zip(TIMING_KEYS, map(float, timing))),
    )


# Units of the flat names, for tables.
def unit_of(name: str, output_unit: str = "mV") -> str:
    """The report unit of a flat name; K and W0 follow the module's output unit (mV or counts)."""
    if name.startswith("K_") and len(name) == 3:
        return f"{output_unit}/g"
    if name.startswith("W0_"):
        return output_unit
    if name.startswith("K_"):
        return "1/g"
    if name.startswith("dR_"):
        return "mm"
    if name in TIMING_KEYS:
        return name.rsplit("_", 1)[1]
    if name in THERMAL_KEYS:
        return f"{output_unit}/degC"
    return "arcmin"
