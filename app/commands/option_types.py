"""Numeric option types for argparse: a value outside its range is refused at parse time, with the
option's name (argparse adds it) and the range, before any work.

The limits come from the stand, the modules and what a run costs:
- MAX_RATE_HZ: above every module profile (100 and 1000 Hz) and the serial and MAVLink modules'
  10 kHz ceiling; MEMS triads of the method's class sample at 4 kHz at most (ADXL355).
- MAX_SEGMENT_S: one still time, oscillation, move or period. Table 4's laws oscillate for
  90 s; an hour at MAX_RATE_HZ is 36 M rows, some 4 GB of run CSV, which a lab machine still
  writes and reads, while a day would not fit on its disk.
- MAX_DWELL_S: ten times the default 60 s dwell; 24 positions of it are 4 hours.
A run's length is the product of a rate and its durations: bounding each keeps the product within
what the disk holds, and the command that makes the run checks the product itself where it must.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from triadcal.plugins.settings import Setting

MAX_RATE_HZ = 10_000.0
MAX_SEGMENT_S = 3600.0
MAX_DWELL_S = 600.0


@dataclass(frozen=True)
class Number:
    """`type=Number(low, high, unit)`: a finite number in [low, high], or (low, high] with open_low."""

    low: float
    high: float
    unit: str = ""
    open_low: bool = False
    integer: bool = False

    @classmethod
    def of(cls, setting: Setting) -> Number:
        """The range a device's setting takes (the sim device's, for the same virtual rig)."""
        low = -math.inf if setting.minimum is None else setting.minimum
        high = math.inf if setting.maximum is None else setting.maximum
        return cls(low, high, setting.unit)

    def __call__(self, text: str) -> float:
        try:
            value = int(text) if self.integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if self.integer else 'a number'}; "
                                             f"give one in {self.range}") from None
        inside = value > self.low if self.open_low else value >= self.low
        if not (math.isfinite(value) and inside and value <= self.high):
            raise argparse.ArgumentTypeError(f"{text} is outside {self.range}")
        return value

    @property
    def range(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        low, high = (str(int(self.low)), str(int(self.high))) if self.integer else (f"{self.low:g}", f"{self.high:g}")
        return f"{'(' if self.open_low else '['}{low}, {high}]{unit}"


RATE_HZ = Number(0.0, MAX_RATE_HZ, "Hz", open_low=True)
DURATION_S = Number(0.0, MAX_SEGMENT_S, "s", open_low=True)  # a move, an oscillation, a period
DWELL_S = Number(0.0, MAX_DWELL_S, "s", open_low=True)
TIME_S = Number(0.0, MAX_SEGMENT_S, "s")  # one that may be none: a still time, a ramp, a still run
SEED = Number(0, 2**63 - 1, integer=True)  # numpy's generators take no negative seed
