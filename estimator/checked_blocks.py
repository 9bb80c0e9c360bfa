"""A run file as the dynamic method reads it: block by block, once a pass, checked on the first.

A run of hours is never in memory whole; each block is checked for plausibility
(plausibility.check_run) as it is first read, and its warnings go to `warn`.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from .dwell import CalibrationInputError
from .dynamic.calibrator import Samples, TemperatureSamples
from .plausibility import check_run
from .runfile import RunData, read_run_blocks


class CheckedBlocks:
    """`blocks()` yields the run's (t, angles, outputs), `blocks.with_temperature()` its temp_C (or
    None) too; call either once per pass."""

    def __init__(self, path: str | Path, warn: Callable[[str], None] | None = None) -> None:
        self.path = Path(path)
        self.meta, _ = read_run_blocks(self.path)
        self.warnings: list[str] = []
        self._warn = warn or self.warnings.append
        self._passes = 0

    def __call__(self) -> Iterator[Samples]:
        for block, angles in self._checked():
            yield block.t, angles, block.outputs

    def with_temperature(self) -> Iterator[TemperatureSamples]:
        for block, angles in self._checked():
            yield block.t, angles, block.outputs, block.temp_C

    def _checked(self) -> Iterator[tuple[RunData, np.ndarray]]:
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
            yield block, block.angles_rad
