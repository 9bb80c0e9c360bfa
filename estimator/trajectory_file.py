"""The trajectory file: a HarmonicLaw or a StaticPlan on disk, in degrees and seconds.

    {"format": "triadcal-motion-profile/1", "law": "harmonic", "A1_deg": .., "T1_s": .., "A2_deg": ..,
     "T2_s": .., "still_s": .., "oscillation_s": .., "ramp_s": .., ...}

or `"law": "static"` with `positions_deg`, `dwell_s` and `move_s`, or `"law": "multiharmonic"` with
`harmonics1`, `harmonics2` (lists of [A_deg, T_s, phase_deg]), `still_s`, `motion_s`, `ramp_s`, or
`"law": "segments"` with `segments1`, `segments2` (lists of [rate_deg_s, hold_s]), `acc_deg_s2`,
`still_s`, `motion_s` (estimator/motion_laws.py); other keys (a plan's design,
its predicted sigmas) are kept by the writer and ignored by the reader. `triadcal plan --out`
writes them, stand plugins and `triadcal plan --trajectory` run them; resources/trajectories ships some.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .jsonfile import read_json, write_json
from .model import DEG
from .motion_laws import MultiHarmonicLaw, SegmentLaw
from .trajectory import HarmonicLaw, StaticPlan, Trajectory

# The name that written files and resources/trajectories carry; "profile" here is the motion (historical).
TRAJECTORY_FORMAT = "triadcal-motion-profile/1"


class TrajectoryFileError(InputError):
    """A trajectory file that cannot be used; the message names the file and the key."""


def trajectory_to_json(trajectory: Trajectory, **extra: Any) -> dict[str, Any]:
    """A runnable description of a HarmonicLaw or StaticPlan in degrees and seconds."""
    if isinstance(trajectory, HarmonicLaw):
        doc = {"format": TRAJECTORY_FORMAT, "law": "harmonic",
               "A1_deg": np.degrees(trajectory.A1_rad), "T1_s": trajectory.T1_s,
               "A2_deg": np.degrees(trajectory.A2_rad), "T2_s": trajectory.T2_s,
               "still_s": trajectory.still_s, "oscillation_s": trajectory.oscillation_s,
               "ramp_s": trajectory.ramp_s}
    elif isinstance(trajectory, StaticPlan):
        doc = {"format": TRAJECTORY_FORMAT, "law": "static",
               "positions_deg": [[float(np.degrees(a)), float(np.degrees(b))] for a, b in trajectory.positions_rad],
               "dwell_s": trajectory.dwell_s, "move_s": trajectory.move_s}
    elif isinstance(trajectory, MultiHarmonicLaw):
        doc = {"format": TRAJECTORY_FORMAT, "law": "multiharmonic",
               **{f"harmonics{i}": [[float(np.degrees(a)), float(T), float(np.degrees(p))] for a, T, p in terms]
                  for i, terms in ((1, trajectory.harmonics1), (2, trajectory.harmonics2))},
               "still_s": trajectory.still_s, "motion_s": trajectory.motion_s, "ramp_s": trajectory.ramp_s}
    elif isinstance(trajectory, SegmentLaw):
        doc = {"format": TRAJECTORY_FORMAT, "law": "segments",
               **{f"segments{i}": [[float(np.degrees(r)), float(h)] for r, h in segments]
                  for i, segments in ((1, trajectory.segments1), (2, trajectory.segments2))},
               "acc_deg_s2": np.degrees(trajectory.acc_rad_s2), "still_s": trajectory.still_s,
               "motion_s": trajectory.motion_s}
    else:
        raise TrajectoryFileError(f"a {type(trajectory).__name__} cannot be written as a trajectory file")
    doc = {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in doc.items()}
    doc.update({k: v for k, v in extra.items() if k not in doc})
    return doc


def trajectory_from_json(doc: Any, where: str = "trajectory") -> Trajectory:
    """The trajectory a JSON document describes; TrajectoryFileError names the key that is wrong."""
    if not isinstance(doc, dict) or doc.get("format") != TRAJECTORY_FORMAT:
        raise TrajectoryFileError(f"{where}: key 'format' must be {TRAJECTORY_FORMAT!r}")

    def number(key: str, minimum: float = 0.0, default: float | None = None) -> float:
        value = doc.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value < minimum:
            raise TrajectoryFileError(f"{where}: key '{key}' must be a number >= {minimum:g}")
        return float(value)

    if doc.get("law") == "harmonic":
        periods = number("T1_s", 1e-3), number("T2_s", 1e-3)
        return HarmonicLaw(number("A1_deg") * DEG, periods[0], number("A2_deg") * DEG, periods[1],
                           number("still_s"), number("oscillation_s"), number("ramp_s", default=15.0))
    if doc.get("law") == "static":
        positions = doc.get("positions_deg")
        def pair(p: object) -> bool:
            return isinstance(p, list) and len(p) == 2 and all(isinstance(v, (int, float)) for v in p)

        if not (isinstance(positions, list) and positions and all(pair(p) for p in positions)):
            raise TrajectoryFileError(f"{where}: key 'positions_deg' must be a list of [lambda1, lambda2] pairs")
        return StaticPlan(tuple((a * DEG, b * DEG) for a, b in positions), number("dwell_s", 1e-3),
                          number("move_s", 1e-3))
    def rows(key: str, width: int, what: str) -> list[list[float]]:
        value = doc.get(key)
        def row(r: object) -> bool:
            return (isinstance(r, list) and len(r) == width
                    and all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in r)
                    and r[1] >= 0)  # a period or a hold time
        if not (isinstance(value, list) and all(row(r) for r in value)):
            raise TrajectoryFileError(f"{where}: key '{key}' must be a list of {what}")
        return [[float(v) for v in r] for r in value]

    if doc.get("law") == "multiharmonic":
        terms = [tuple((a * DEG, T, p * DEG) for a, T, p in rows(f"harmonics{i}", 3, "[A_deg, T_s > 0, phase_deg]"))
                 for i in (1, 2)]
        if any(T <= 0 for axis in terms for _, T, _ in axis):
            raise TrajectoryFileError(f"{where}: every period in 'harmonics1' and 'harmonics2' must be positive")
        return MultiHarmonicLaw(terms[0], terms[1], number("still_s"), number("motion_s"), number("ramp_s"))
    if doc.get("law") == "segments":
        segments = [tuple((r * DEG, h) for r, h in rows(f"segments{i}", 2, "[rate_deg_s, hold_s >= 0]"))
                    for i in (1, 2)]
        return SegmentLaw(segments[0], segments[1], number("acc_deg_s2", 1e-6) * DEG, number("still_s"),
                          number("motion_s"))
    raise TrajectoryFileError(f"{where}: key 'law' must be 'harmonic', 'static', 'multiharmonic' or 'segments'")


def load_trajectory(path: str | Path) -> Trajectory:
    return trajectory_from_json(read_json(path, TrajectoryFileError), Path(path).name)


def save_trajectory(path: str | Path, trajectory: Trajectory, **extra: Any) -> None:
    write_json(path, trajectory_to_json(trajectory, **extra))
