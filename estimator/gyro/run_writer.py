"""A run with gyro columns written block by block (as estimator/runfile.py's RunWriter writes an
accelerometer run), so a long IMU recording is never in memory whole: `triadcal import`'s and the
recorder's export's writer. The CSV appears atomically when the block ends without error, then its
sidecar with the `gyro` (and `site`) block."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import WriteError, atomic_open
from ..jsonfile import write_json
from ..runfile import CSV_HEADER, RunMeta, sidecar_path
from .model import Site
from .runfile import GyroSpec, gyro_columns, with_gyro_blocks

# A gyro its module (or the file it came from) gives in deg/s: the nominal one unit per deg/s, no bias.
DPS_SPEC = GyroSpec((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))


class GyroRunWriter:
    """`with GyroRunWriter(path, meta, spec, with_angles=..) as w: w.write(t, angles_rad, outputs, gyro)`."""

    def __init__(self, csv_path: str | Path, meta: RunMeta, spec: GyroSpec, site: Site | None = None, *,
                 with_angles: bool) -> None:
        self.path = Path(csv_path)
        self.meta, self.spec, self.site = meta, spec, site
        self.with_angles = with_angles
        self.names = [CSV_HEADER[0], *(CSV_HEADER[1:3] if with_angles else ()), *CSV_HEADER[3:],
                      *gyro_columns(meta.output_unit)]
        self.rows = 0
        self._open = atomic_open(self.path, newline="")

    def __enter__(self) -> GyroRunWriter:
        self._out = self._open.__enter__()
        self._out.write(",".join([*CSV_HEADER, *gyro_columns(self.meta.output_unit)]) + "\n")
        return self

    def write(self, t: np.ndarray, angles_rad: np.ndarray | None, outputs: np.ndarray, gyro: np.ndarray) -> None:
        columns = [np.asarray(t, float)[:, None]]
        if self.with_angles:
            if angles_rad is None:
                raise ValueError(f"{self.path}: a run with angle readings needs them in every block")
            columns.append(np.degrees(angles_rad))
        table = np.hstack([*columns, outputs, gyro])
        bad = np.argwhere(~np.isfinite(table))
        if len(bad):
            row, col = bad[0]
            raise WriteError(f"{self.path}: not written: row {self.rows + row + 2}, column {self.names[col]} "
                             f"is {table[row, col]}")
        angle_cells = "%.9f,%.9f" if self.with_angles else ","
        np.savetxt(self._out, table, fmt=f"%.6f,{angle_cells}" + ",%.6f" * 6)
        self.rows += len(table)

    def __exit__(self, *exc_info: Any) -> None:
        self._open.__exit__(*exc_info)
        if exc_info[0] is None:
            write_json(sidecar_path(self.path), with_gyro_blocks(self.meta, self.spec, self.site).to_json())
