"""The fixture a lab keeps: which modules sit where on the platter (their serials and lever arms).

    {"format": "triadcal-fixture/1", "name": "...",
     "modules": [{"serial": "SN-1", "R_nominal_mm": [133, 25, 36]}, ...]}

Each module's nominal lever arm is in frame 2 (METHOD.md section 2), in mm; a session's
sidecars carry it as R_nominal_mm. resources/fixtures/ ships an example.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..jsonfile import read_json, write_json
from ..runfile import RunFileError

FIXTURE_FORMAT = "triadcal-fixture/1"
SERIAL_CHARACTERS = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.")


class FixtureFileError(RunFileError):
    """A fixture file that cannot be used; the message names the file and the defect."""


@dataclass(frozen=True)
class Fixture:
    serials: tuple[str, ...]
    R_nominal_mm: tuple[tuple[float, float, float], ...]
    name: str = ""

    def __len__(self) -> int:
        return len(self.serials)

    def output_slices(self) -> dict[str, slice]:
        """Each triad's columns in the outputs of a module that samples them all: triad k in 3k..3k+2."""
        return {serial: slice(3 * k, 3 * k + 3) for k, serial in enumerate(self.serials)}

    @classmethod
    def evenly(cls, modules: int, R_first_mm: tuple[float, float, float]) -> Fixture:
        """`modules` modules SN-1.. evenly round the platter axis (x2) at R_first's radius and height."""
        x, y, z = R_first_mm
        radius, start = math.hypot(y, z), math.atan2(z, y)
        angles = start + 2 * np.pi * np.arange(modules) / modules
        return cls(tuple(f"SN-{k + 1}" for k in range(modules)),
                   tuple((x, radius * float(np.cos(a)), radius * float(np.sin(a))) for a in angles),
                   f"{modules} modules evenly round the platter")

    def to_json(self) -> dict[str, Any]:
        return {"format": FIXTURE_FORMAT, "name": self.name,
                "modules": [{"serial": s, "R_nominal_mm": list(r)} for s, r in zip(self.serials, self.R_nominal_mm)]}

    def save(self, path: str | Path) -> None:
        write_json(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> Fixture:
        path = Path(path)
        return cls.from_json(read_json(path, FixtureFileError), path.name)

    @classmethod
    def from_json(cls, doc: Any, name: str) -> Fixture:
        """The fixture a document holds; FixtureFileError names `name` and the defect."""
        if not isinstance(doc, dict) or doc.get("format") != FIXTURE_FORMAT:
            raise FixtureFileError(f"{name}: expected a JSON object with format {FIXTURE_FORMAT!r}")
        modules = doc.get("modules")
        if not isinstance(modules, list) or not modules:
            raise FixtureFileError(f"{name}: key 'modules' must be a non-empty list")
        serials, arms = [], []
        for k, module in enumerate(modules, start=1):
            serial = module.get("serial") if isinstance(module, dict) else None
            arm = module.get("R_nominal_mm") if isinstance(module, dict) else None
            if not isinstance(serial, str) or not serial or not set(serial) <= SERIAL_CHARACTERS:
                raise FixtureFileError(f"{name}: module {k}: 'serial' must be letters, digits, '-', '_' or '.', "
                                       f"got {serial!r}")
            if serial in serials:
                raise FixtureFileError(f"{name}: module {k}: serial {serial!r} is listed twice")
            if (not isinstance(arm, list) or len(arm) != 3 or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in arm)):
                raise FixtureFileError(f"{name}: module {serial}: 'R_nominal_mm' must be three finite numbers")
            serials.append(serial)
            arms.append((float(arm[0]), float(arm[1]), float(arm[2])))
        return cls(tuple(serials), tuple(arms), str(doc.get("name", "")))
