"""The stand's errors estimated from a session: `stand.json` (METHOD.md section 8).

    {"format": "accel-triad-stand/1", "method": "dynamic", "modules": ["SN-1", ...],
     "stand": {"delta_psi_arcmin": .., "delta_theta_c_arcmin": .., "delta_lambda2_arcmin": ..},
     "sigma": {the same keys}, "covariance_arcmin2": [[..3]x3] or null,
     "alone": {"SN-1": {"stand": {..}, "sigma": {..}}, ...}, "duration_s": .., "samples": ..}

"alone" holds each module's own estimate of the stand, before the fusion (for comparison).
Without the level reading delta_lambda2 is null and so is the covariance.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..jsonfile import read_json, write_json
from ..model import ARCMIN
from ..results import STAND_KEYS, CalibrationResult, ResultFileError
from ..tables import text_table, value_with_sigma
from .fusion import JointEstimate

STAND_FORMAT = "accel-triad-stand/1"
Flat = dict[str, float | None]


@dataclass(frozen=True)
class StandResult:
    values: Flat                       # STAND_KEYS, arcmin
    sigma: Flat
    covariance_arcmin2: tuple[tuple[float, ...], ...] | None
    modules: tuple[str, ...]
    duration_s: float
    samples: int
    alone: dict[str, dict[str, Flat]] = field(default_factory=dict)   # serial -> {"stand": .., "sigma": ..}

    @classmethod
    def from_joint(cls, joint: JointEstimate, separable: bool, modules: tuple[str, ...],
                   alone: Mapping[str, CalibrationResult], duration_s: float, samples: int) -> StandResult:
        values: list[float | None] = [float(x) / ARCMIN for x in joint.stand]
        sigma: list[float | None] = [math.sqrt(float(joint.stand_covariance[i, i])) / ARCMIN for i in range(3)]
        if not separable:
            values[2] = sigma[2] = None   # dlambda2 needs the level reading
        cov = tuple(tuple(float(x) / ARCMIN**2 for x in row) for row in joint.stand_covariance) if separable else None
        return cls(dict(zip(STAND_KEYS, values)), dict(zip(STAND_KEYS, sigma)), cov, modules, duration_s, samples,
                   {s: {"stand": dict(r.values.stand or {}), "sigma": dict((r.sigma.stand if r.sigma else None) or {})}
                    for s, r in alone.items()})

    def to_json(self) -> dict[str, Any]:
        return {"format": STAND_FORMAT, "method": "dynamic", "modules": list(self.modules),
                "stand": dict(self.values), "sigma": dict(self.sigma),
                "covariance_arcmin2": None if self.covariance_arcmin2 is None else [list(r) for r in
                                                                                     self.covariance_arcmin2],
                "alone": self.alone, "duration_s": self.duration_s, "samples": self.samples}

    @classmethod
    def from_json(cls, doc: Any, where: str = "stand result") -> StandResult:
        if not isinstance(doc, dict):
            raise ResultFileError(f"{where}: must be a JSON object")
        if doc.get("format") != STAND_FORMAT:
            raise ResultFileError(f"{where}: key 'format' is {doc.get('format')!r}, expected {STAND_FORMAT!r}")
        values, sigma = (_stand(doc.get(key), f"{where}: key '{key}'") for key in ("stand", "sigma"))
        if any(s is not None and s < 0 for s in sigma.values()):
            raise ResultFileError(f"{where}: key 'sigma': a sigma is >= 0")
        cov = doc.get("covariance_arcmin2")
        if cov is not None and not (isinstance(cov, list) and len(cov) == 3 and all(
                isinstance(r, list) and len(r) == 3 and all(_finite(x) for x in r) for r in cov)):
            raise ResultFileError(f"{where}: key 'covariance_arcmin2' must be 3x3 finite numbers or null")
        modules = doc.get("modules")
        if not isinstance(modules, list) or not all(isinstance(m, str) for m in modules):
            raise ResultFileError(f"{where}: key 'modules' must be a list of serial numbers")
        alone = doc.get("alone", {})
        if not isinstance(alone, dict):
            raise ResultFileError(f"{where}: key 'alone' must be an object")
        alone = {s: {k: _stand(v.get(k) if isinstance(v, dict) else None, f"{where}: alone.{s}.{k}")
                     for k in ("stand", "sigma")} for s, v in alone.items()}
        duration, samples = doc.get("duration_s", 0.0), doc.get("samples", 0)
        if not _finite(duration) or isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
            raise ResultFileError(f"{where}: keys 'duration_s' and 'samples' must be a number and a whole number")
        return cls(values, sigma, None if cov is None else tuple(tuple(float(x) for x in r) for r in cov),
                   tuple(modules), float(duration), samples, alone)

    def table(self) -> str:
        """The fused stand errors beside each module's own estimate of them."""
        serials = list(self.alone)
        rows = [["parameter", "session: value ± sigma", *(f"{s} alone" for s in serials)]]
        for key in STAND_KEYS:
            rows.append([key.removesuffix("_arcmin"), value_with_sigma(self.values[key], self.sigma[key], "arcmin"),
                         *(value_with_sigma(self.alone[s]["stand"][key], self.alone[s]["sigma"][key], "arcmin")
                           for s in serials)])
        head = (f"stand errors (arcmin), fused from {len(self.modules)} modules: {self.samples} samples, "
                f"{self.duration_s:.1f} s")
        return head + "\n" + text_table(rows)

    def save(self, path: str | Path) -> None:
        write_json(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> StandResult:
        return cls.from_json(read_json(path, ResultFileError), Path(path).name)


def _finite(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _stand(doc: object, where: str) -> Flat:
    if not isinstance(doc, dict) or set(doc) != set(STAND_KEYS):
        raise ResultFileError(f"{where}: must hold {', '.join(STAND_KEYS)}")
    if not all(v is None or _finite(v) for v in doc.values()):
        raise ResultFileError(f"{where}: values must be finite numbers or null")
    return {k: (None if doc[k] is None else float(doc[k])) for k in STAND_KEYS}
