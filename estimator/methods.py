"""The calibration methods, one row each: what the report calls them, the order tables list them
in, their colour in plots, what each observes, how it calibrates, whether it runs live. Every
table, report, command and window reads them from here; a method is added as a row.

It imports no estimator module: the result format reads it (a result names its method), and
each method's module imports the result format. So a row names its calibrating function by
module, imported when the method runs, as `app/cli.py` names its commands' modules.
"""
from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Calibrator:
    """How a method turns a run into a result: `function(run, **options)` in an estimator module,
    a RunData in and a CalibrationResult out."""

    module: str          # in triadcal.estimator
    function: str

    def __call__(self, run: Any, **options: Any) -> Any:
        return getattr(importlib.import_module(f"{__package__}.{self.module}"), self.function)(run, **options)


@dataclass(frozen=True)
class Method:
    name: str                  # a result's `method`, and a session's key for its result
    title: str                 # as the report prints it
    colour: str                # in plots
    estimates_stand: bool = False          # the stand's levelling errors dpsi, dtheta_c, dlambda2
    estimates_lever_arm: bool = False      # dR
    estimates_timing: bool = False         # the two clocks: angle offset and drift (METHOD.md section 9)
    estimates_nonlinearity: bool = False   # K_ij (the dynamic method when asked to)
    sees_orientation: bool = True          # False: its angles are in a frame convention of its own
    calibrator: Calibrator | None = None
    # What `triadcal calibrate` may set for it: its calibrator's keywords (the dynamic method's: DynamicOptions').
    options: frozenset[str] = frozenset()
    live: bool = False                     # runs in the window while its procedure runs
    calibration_rank: int | None = None    # a calibration file takes the lowest-ranked result; None: never
    derived_from: str | None = None        # the method whose result, corrected, this is (its result's method)
    derived_by: str | None = None          # the extra key that marks such a result
    truth: bool = False                    # the simulator's truth: the reference, not a measurement

    def calibrate(self, run: Any, **options: Any) -> Any:
        """The method's result on a run (a RunData); a derived method and the truth have none of their own."""
        if self.calibrator is None:
            raise ValueError(f"the {self.name} method calibrates no run by itself")
        return self.calibrator(run, **options)


# Options of finding the dwells: from the angle readings, and (scalar) from the outputs alone.
DWELL_DETECTION = frozenset({"min_dwell_s", "settle_s", "tolerance_deg", "first_samples"})
SIGNAL_DETECTION = frozenset({"detector", "init_still_s", "window_samples", "threshold_multiplier", "trim_s"})

ROWS = (
    Method("static", "standard (static)", "#d62728", estimates_nonlinearity=True,
           calibrator=Calibrator("static", "calibrate_static"), options=DWELL_DETECTION | {"correction"},
           live=True, calibration_rank=1),
    # the static run corrected by the levelling the session's dynamic run estimated
    Method("static corrected", "standard (static), corrected", "#ff7f0e", estimates_nonlinearity=True,
           derived_from="static", derived_by="levelling_from"),
    Method("scalar", "scalar", "#2ca02c", sees_orientation=False,
           calibrator=Calibrator("scalar", "calibrate_scalar"), options=DWELL_DETECTION | SIGNAL_DETECTION,
           calibration_rank=2),
    Method("dynamic", "dynamic", "#1f77b4", estimates_stand=True, estimates_lever_arm=True, estimates_timing=True,
           estimates_nonlinearity=True, calibrator=Calibrator("dynamic", "calibrate_dynamic"),
           options=frozenset({"track", "nonlinearity", "angle_offset_ms"}), live=True, calibration_rank=0),
    Method("truth", "truth", "#000000", truth=True),
)
METHODS: dict[str, Method] = {m.name: m for m in ROWS}   # in the order tables and reports list them
RESULT_METHODS = tuple(m.name for m in ROWS if m.derived_from is None)   # what a result file may name
# The methods a calibration file may take, the preferred first.
PREFERENCE = tuple(m.name for m in sorted((m for m in ROWS if m.calibration_rank is not None),
                                          key=lambda m: m.calibration_rank or 0))


def order(name: str) -> int:
    """Where tables and reports list the method."""
    return list(METHODS).index(name)


def row_of(method: str, extra: Mapping[str, Any]) -> Method:
    """The row of a result, by its method and extra keys: a derived method's result names its
    base's method and carries the derived row's marker key."""
    return next((m for m in ROWS if m.derived_from == method and m.derived_by in extra), METHODS[method])
