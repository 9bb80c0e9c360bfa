"""A recording's binary file read back: its whole rows, and what it holds that is none.

A crash leaves a torn last row; a damaged copy may end in bytes that were never written by
the recorder. Rows are float64, and every row the recorder writes is finite with a `lost`
count that is a whole number, so a row of anything else (random bytes read as doubles) is
no reading. Those rows and a partial row at the end are ignored and said in one line; the
file itself is never changed.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAX_LOST = 2.0 ** 31  # more lost readings before one than any link could have missed


@dataclass(frozen=True)
class RawRows:
    rows: np.ndarray
    ignored: str | None  # the line that says what was ignored, None if nothing


def read_rows(path: Path, stored: int, lost_column: int, dtype: np.dtype) -> RawRows:
    """The file's rows `stored` values wide, whole and plausible; `lost_column` holds the count."""
    size = path.stat().st_size
    row_bytes = stored * dtype.itemsize
    whole = size // row_bytes
    rows = np.fromfile(path, dtype, count=whole * stored).reshape(whole, stored).astype(float)
    lost = rows[:, lost_column]
    with np.errstate(invalid="ignore"):
        plausible = np.isfinite(rows).all(axis=1) & (lost >= 0) & (lost < MAX_LOST) & (lost == np.round(lost))
    bad_rows, torn = int(np.count_nonzero(~plausible)), size - whole * row_bytes
    if not bad_rows and not torn:
        return RawRows(rows, None)
    parts = [f"{bad_rows} rows of {row_bytes} bytes that are no readings"] if bad_rows else []
    parts += [f"a partial row of {torn} bytes at the end"] if torn else []
    return RawRows(rows[plausible], f"{path}: ignored {bad_rows * row_bytes + torn} bytes ({' and '.join(parts)})")
