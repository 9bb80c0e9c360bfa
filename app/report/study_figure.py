"""The figure of a Monte-Carlo study (estimator/study.py): per parameter group, each method's
RMS error against the truth (solid) and RMS stated uncertainty u (dashed) against the
study's variable. matplotlib's object API only, written through the atomic writer.
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from matplotlib.figure import Figure

from triadcal.estimator.methods import METHODS
from triadcal.estimator.rendered import write_rendered
from triadcal.estimator.study import GROUPS, STUDIED, StudyRow

GROUP_TITLES = {"W0": "bias W0", "dK": "scale factor dK", "angles": "misalignment angles"}


def _x(row: StudyRow, variable: str) -> float:
    if variable == "zeros":
        return row.point.zero_arcmin
    return row.point.levelling_arcmin if variable == "levelling" else row.point.duration_s / 60.0


def study_figure(rows: Sequence[StudyRow], variable: str, title: str) -> Figure:
    """variable: "levelling" or "zeros" (x in arcmin), or "duration" (x: the test's duration in minutes, log)."""
    fig = Figure(figsize=(12.0, 4.2), layout="constrained")
    axes = fig.subplots(1, len(GROUPS))
    for ax, (group, (unit, _)) in zip(axes, GROUPS.items()):
        for method in STUDIED:
            mine = sorted((r for r in rows if r.point.method == method and group in r.groups),
                          key=lambda r: _x(r, variable))
            if not mine:
                continue
            x = [_x(r, variable) for r in mine]
            colour = METHODS[method].colour
            ax.plot(x, [r.groups[group].rms_error for r in mine], "o-", color=colour, label=f"{method}: RMS error")
            ax.plot(x, [r.groups[group].rms_u for r in mine], "s--", color=colour, mfc="none",
                    label=f"{method}: RMS stated u")
        ax.set_yscale("log")
        if variable == "duration":
            ax.set_xscale("log")
            ax.set_xlabel("test duration, min")
        elif variable == "zeros":
            ax.set_xlabel("angle sensors' zero offset on each axis, arcmin")
        else:
            ax.set_xlabel("levelling error about each axis, arcmin")
        ax.set_ylabel(unit)
        ax.set_title(GROUP_TITLES[group])
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return fig


def save_study_figure(path: str | Path, rows: Sequence[StudyRow], variable: str, title: str) -> Path:
    figure = study_figure(rows, variable, title)
    return write_rendered(path, lambda out: figure.savefig(out, format="png", dpi=110))
