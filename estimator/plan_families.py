"""The families of motion the shortest-plan search explores, each as search variables -> a law.

Every family maps a vector within its `bounds` to a law that runs for the longest time
considered (the search cuts it at the shortest time that meets the requirement) and is
within the stand's rate limit by construction; the acceleration and travel are checked
by `limit_excess`. Values are rounded to what a trajectory file states, so the search
sees the law it writes.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .limits import StandLimits
from .model import DEG
from .motion_laws import MultiHarmonicLaw, SegmentLaw, transition_s
from .trajectory import HarmonicLaw, Trajectory

Law = HarmonicLaw | MultiHarmonicLaw | SegmentLaw


@dataclass(frozen=True)
class Family:
    name: str
    bounds: list[tuple[float, float]]
    law: Callable[[np.ndarray, StandLimits, float], Law]


def amplitude_limits(limits: StandLimits) -> list[float]:
    """The largest swing about zero of each axis, deg (two turns of the outer axis, one of the inner)."""
    out = [360.0 * 2, 360.0]
    for axis, span in enumerate((limits.lambda1_range_rad, limits.lambda2_range_rad)):
        if span is not None:
            out[axis] = min(out[axis], float(np.degrees(min(abs(span[0]), abs(span[1])))))
    return out


def _harmonic(x: np.ndarray, limits: StandLimits, max_motion_s: float) -> HarmonicLaw:
    """Periods follow from the fraction u of the rate limit each axis uses on its plateau."""
    A1, u1, A2, u2, ramp_s, still_s = x
    A1, A2 = round(A1, 1), round(A2, 1)
    T1 = round(2 * np.pi * A1 * DEG / (u1 * limits.peak_rate_rad_s), 2)
    T2 = round(2 * np.pi * A2 * DEG / (u2 * limits.peak_rate_rad_s), 2)
    return HarmonicLaw(A1 * DEG, T1, A2 * DEG, T2, round(still_s, 1), max_motion_s, round(ramp_s, 1))


def _multi_harmonic(x: np.ndarray, limits: StandLimits, max_motion_s: float) -> MultiHarmonicLaw:
    """Each axis: a fundamental and a harmonic n = 2 or 3 of it; the rate plateau of the sum
    is within the limit by construction (the rate amplitudes add at most)."""
    A1, u1, b1, n1, A2, u2, b2, n2, ramp_s, still_s = x
    axes = []
    for A, u, b, n in ((A1, u1, b1, n1), (A2, u2, b2, n2)):
        order = 2 + int(n >= 0.5)
        A, b = round(A, 1), round(b, 3)
        T = round(2 * np.pi * A * DEG * (1 + abs(b) * order) / (u * limits.peak_rate_rad_s), 2)
        axes.append(((A * DEG, T, 0.0), (round(b * A, 2) * DEG, round(T / order, 4), 0.0)))
    return MultiHarmonicLaw(axes[0], axes[1], round(still_s, 1), max_motion_s, round(ramp_s, 1))


def _segments(x: np.ndarray, limits: StandLimits, max_motion_s: float) -> SegmentLaw:
    """Each axis repeats: rate +u R for h s, then rate v u R for d s (v = 0 a dwell, v = -1 a reversal);
    the turns take the stand's whole acceleration. The outer axis starts with half a hold, so
    that its swing is about zero when it reverses."""
    u1, h1, v1, d1, u2, h2, v2, d2, still_s = x
    acc = limits.peak_acc_rad_s2
    axes = []
    for u, h, v, d, first in ((u1, h1, v1, d1, 0.5), (u2, h2, v2, d2, 1.0)):
        rate, back = round(u * np.degrees(limits.peak_rate_rad_s), 1), round(v, 2)
        h, d = round(h, 2), round(d, 2)
        cycle = h + d + 2 * transition_s(rate * (1 - back) * DEG, acc)
        repeats = int(np.ceil(max_motion_s / max(cycle, 1e-3))) + 1
        pair = [(rate * DEG, h), (back * rate * DEG, d)]
        axes.append(tuple([(rate * DEG, round(first * h, 2)), pair[1]] + pair * repeats))
    return SegmentLaw(axes[0], axes[1], acc, round(still_s, 1), max_motion_s)


def families(limits: StandLimits) -> list[Family]:
    a1, a2 = amplitude_limits(limits)
    return [
        Family("harmonic", [(5.0, a1), (0.3, 1.0), (5.0, a2), (0.3, 1.0), (1.0, 30.0), (0.0, 20.0)], _harmonic),
        Family("multi-harmonic", [(5.0, a1), (0.3, 1.0), (-0.3, 0.3), (0.0, 1.0), (5.0, a2), (0.3, 1.0),
                                  (-0.3, 0.3), (0.0, 1.0), (1.0, 30.0), (0.0, 20.0)], _multi_harmonic),
        Family("segments", [(0.3, 1.0), (0.0, 10.0), (-1.0, 1.0), (0.0, 10.0), (0.0, 1.0), (0.0, 10.0),
                            (-1.0, 1.0), (0.0, 10.0), (0.0, 20.0)], _segments),
    ]


def starts_moving_s(law: Trajectory) -> float:
    """Where a cut may first fall: not mid-start of an enveloped law."""
    still = float(getattr(law, "still_s", 0.0))
    return still + float(getattr(law, "ramp_s", 0.0))


def with_motion_s(law: Law, motion_s: float) -> Law:
    """The same law cut at motion_s after its still time."""
    if isinstance(law, HarmonicLaw):
        return replace(law, oscillation_s=motion_s)
    return replace(law, motion_s=motion_s)
