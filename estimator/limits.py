"""What a stand can do: the planner fits motions inside it, the drivers refuse what exceeds it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory, peak_rate_and_acceleration

Span = tuple[float, float]


@dataclass(frozen=True)
class StandLimits:
    """Peak rate and acceleration (rad/s, rad/s^2) and each axis's angle range (rad)."""

    peak_rate_rad_s: float
    peak_acc_rad_s2: float
    lambda1_range_rad: Span | None = None  # None: unlimited rotation
    lambda2_range_rad: Span | None = None

    def violations(self, trajectory: Trajectory) -> list[str]:
        """Human-readable reasons why the stand cannot run this motion; empty if it can."""
        problems = []
        rate, acc = peak_rate_and_acceleration(trajectory)
        if rate > self.peak_rate_rad_s * (1 + 1e-9):
            problems.append(f"peak rate {np.degrees(rate):.1f} deg/s exceeds the stand's "
                            f"{np.degrees(self.peak_rate_rad_s):.1f} deg/s")
        if acc > self.peak_acc_rad_s2 * (1 + 1e-9):
            problems.append(f"peak acceleration {np.degrees(acc):.1f} deg/s^2 exceeds the stand's "
                            f"{np.degrees(self.peak_acc_rad_s2):.1f} deg/s^2")
        t = np.arange(0.0, trajectory.duration_s, 0.01)
        angles = trajectory.evaluate(t).angle
        for axis, span in enumerate((self.lambda1_range_rad, self.lambda2_range_rad)):
            if span is not None:
                lo, hi = angles[:, axis].min(), angles[:, axis].max()
                if lo < span[0] - 1e-9 or hi > span[1] + 1e-9:
                    problems.append(f"lambda{axis + 1} spans {np.degrees(lo):.1f}..{np.degrees(hi):.1f} deg, "
                                    f"outside the stand's {np.degrees(span[0]):.1f}..{np.degrees(span[1]):.1f} deg")
        return problems

    def position_violations(self, lambda1: float, lambda2: float) -> list[str]:
        """Why the stand cannot hold this position; empty if it can (drivers raise LimitError on these)."""
        problems = []
        for axis, (value, span) in enumerate(((lambda1, self.lambda1_range_rad), (lambda2, self.lambda2_range_rad))):
            if span is not None and not span[0] <= value <= span[1]:
                problems.append(f"lambda{axis + 1} = {np.degrees(value):.3f} deg is outside the stand's range "
                                f"{np.degrees(span[0]):.1f}..{np.degrees(span[1]):.1f} deg")
        return problems
