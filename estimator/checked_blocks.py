"""A run file as the dynamic method reads it: block by block, once a pass, checked on the first.

A run of hours is never in memory whole; each block is checked for plausibility
(plausibility.check_run) as it is first read, and its warnings go to `warn`.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

from .dwell import CalibrationInputError
from .dynamic.calibrator import Samples
from .plausibility import check_run
from .runfile import read_run_blocks


class CheckedBlocks:
    """`blocks()` yields the run's (t, angles, outputs); call it once per pass."""

    def __init__(self, path: str | Path, warn: Callable[[str], None] | None = None) -> None:
        self.path = Path(path)
        self.meta, _ = read_run_blocks(self.path)
        self.warnings: list[str] = []
        self._warn = warn or self.warnings.append
        self._passes = 0

    def __call__(self) -> Iterator[Samples]:
        self._passes += 1
        row = 2
        for block in read_run_blocks(self.path)[1]:
            if block.angles_rad is None:
                raise CalibrationInputError("the run has no angle readings (lambda columns empty): "
                                            "the dynamic method needs them")
            if self._passes == 1:
                for warning in check_run(block, first_row=row):
                    self._warn(warning)
            row += block.samples
            yield block.t, block.angles_rad, block.outputs
