"""The fixture a lab keeps: which modules sit where on the platter (their serials and lever arms).

Each module's nominal lever arm is in frame 2 (METHOD.md section 2), in mm; a session's
sidecars carry it as R_nominal_mm. Its file is fixture_file's.
"""
from __future__ import annotations

import math
import unicodedata
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

# The stems of the files a session folder holds beside its modules' (session.json, the session
# format's; stand.json, the stand's errors), compared as a case-blind file system would: a module
# of such a serial would overwrite one of them.
RESERVED_STEMS = frozenset({"session", "stand"})
# Names Windows keeps for devices, whatever the extension.
DEVICE_NAMES = frozenset({"con", "prn", "aux", "nul", *(f"com{k}" for k in range(1, 10)),
                          *(f"lpt{k}" for k in range(1, 10))})
# Bytes of a serial as a file-name stem: with the longest suffix added to it ("-static_corrected-result.json")
# and a temporary's affixes, well inside the 255 bytes a file name may have.
MAX_SERIAL_BYTES = 100
PATH_SEPARATORS = ("/", "\\")


class SerialNameError(InputError):
    """A serial that cannot name a module's files; the message says why."""


def serial_file_stem(serial: str) -> str:
    """The stem of a module's files (`<stem>.csv`, `<stem>.json`, ...): the serial itself, refused in one
    line where it cannot be one. Every per-module file name is made through here."""
    shown = repr(serial) if len(serial) <= 40 else f"{serial[:40]!r}... ({len(serial)} characters)"
    if not serial.strip():
        raise SerialNameError(f"serial {shown} is empty; give the module's serial")
    if serial in (".", "..") or any(sep in serial for sep in PATH_SEPARATORS):
        raise SerialNameError(f"serial {shown} would name a folder, not a file; a serial has no '/', '\\', "
                              "and is not '.' or '..'")
    if any(unicodedata.category(ch) == "Cc" for ch in serial):
        raise SerialNameError(f"serial {shown} holds a control character; use printable characters")
    if serial.casefold() in RESERVED_STEMS:
        raise SerialNameError(f"serial {shown} would overwrite the session's own {serial.casefold()}.json; "
                              f"a module's serial is none of {', '.join(sorted(RESERVED_STEMS))}")
    if serial.split(".")[0].casefold() in DEVICE_NAMES:
        raise SerialNameError(f"serial {shown} names a device on Windows, not a file; rename the module")
    if len(serial.encode()) > MAX_SERIAL_BYTES:
        raise SerialNameError(f"serial {shown} is longer than a file name allows ({len(serial.encode())} bytes, "
                              f"at most {MAX_SERIAL_BYTES})")
    return serial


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
