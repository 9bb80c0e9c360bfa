"""The fixture file: a Fixture on disk.

    {"format": "triadcal-fixture/1", "name": "...",
     "modules": [{"serial": "SN-1", "R_nominal_mm": [133, 25, 36]}, ...]}

resources/fixtures/ ships an example.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..jsonfile import read_json, write_json
from ..runfile import RunFileError
from .fixture import Fixture, SerialNameError, serial_file_stem

FIXTURE_FORMAT = "triadcal-fixture/1"
SERIAL_CHARACTERS = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.")


class FixtureFileError(RunFileError):
    """A fixture file that cannot be used; the message names the file and the defect."""


def read_fixture(path: str | Path) -> Fixture:
    path = Path(path)
    return fixture_from_json(read_json(path, FixtureFileError), path.name)


def write_fixture(path: str | Path, fixture: Fixture) -> None:
    write_json(path, fixture_to_json(fixture))


def fixture_to_json(fixture: Fixture) -> dict[str, Any]:
    return {"format": FIXTURE_FORMAT, "name": fixture.name,
            "modules": [{"serial": s, "R_nominal_mm": list(r)} for s, r in zip(fixture.serials, fixture.R_nominal_mm)]}


def fixture_from_json(doc: Any, name: str) -> Fixture:
    """The fixture a document holds; FixtureFileError names `name` and the defect."""
    if not isinstance(doc, dict) or doc.get("format") != FIXTURE_FORMAT:
        raise FixtureFileError(f"{name}: expected a JSON object with format {FIXTURE_FORMAT!r}")
    modules = doc.get("modules")
    if not isinstance(modules, list) or not modules:
        raise FixtureFileError(f"{name}: key 'modules' must be a non-empty list")
    serials: list[str] = []
    arms: list[tuple[float, float, float]] = []
    for k, module in enumerate(modules, start=1):
        serial = module.get("serial") if isinstance(module, dict) else None
        arm = module.get("R_nominal_mm") if isinstance(module, dict) else None
        if not isinstance(serial, str) or not serial or not set(serial) <= SERIAL_CHARACTERS:
            raise FixtureFileError(f"{name}: module {k}: 'serial' must be letters, digits, '-', '_' or '.', "
                                   f"got {serial!r}")
        try:
            serial_file_stem(serial)
        except SerialNameError as exc:
            raise FixtureFileError(f"{name}: module {k}: {exc}") from None
        if serial.casefold() in (s.casefold() for s in serials):   # one file on a case-blind file system
            raise FixtureFileError(f"{name}: module {k}: serial {serial!r} is listed twice")
        if (not isinstance(arm, list) or len(arm) != 3 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in arm)):
            raise FixtureFileError(f"{name}: module {serial}: 'R_nominal_mm' must be three finite numbers")
        serials.append(serial)
        arms.append((float(arm[0]), float(arm[1]), float(arm[2])))
    return Fixture(tuple(serials), tuple(arms), str(doc.get("name", "")))
