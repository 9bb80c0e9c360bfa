"""The one line said of a calibration file that carries no content hash (accepted: files written
before triadcal sealed them have none), on stderr so that a command's output stays its own."""
from __future__ import annotations

import sys

from triadcal.estimator.calfile import CalibrationFile


def noted(cal: CalibrationFile, where: str) -> CalibrationFile:
    """`cal`, after its note, if it has one, is printed."""
    note = cal.unhashed_note(where)
    if note is not None:
        print(f"note: {note}", file=sys.stderr)
    return cal
