"""Each parameter's drift over a module's calibrations: a text table and a plot."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from triadcal.estimator.rendered import write_rendered
from triadcal.estimator.results import unit_of

from .shown import shown
from .store import StoredCalibration


@dataclass(frozen=True)
class Drift:
    name: str
    unit: str
    count: int
    first: float
    last: float
    change: float
    change_in_sigma: float | None  # (last - first) / sqrt(s_first^2 + s_last^2)
    spread: float                  # max - min


def parameter_names(calibrations: list[StoredCalibration]) -> list[str]:
    """Every parameter some calibration has a number for, in the results' order."""
    names: dict[str, None] = {}
    for cal in calibrations:
        names.update({n: None for n, v in cal.values.items() if v is not None})
    return list(names)


def series(calibrations: list[StoredCalibration], name: str):
    """(dates, values, sigmas) of one parameter, over the calibrations that have it."""
    points = [(c.date, c.values[name], c.sigmas.get(name)) for c in calibrations if c.values.get(name) is not None]
    return [p[0] for p in points], [p[1] for p in points], [p[2] for p in points]


def drifts(calibrations: list[StoredCalibration]) -> list[Drift]:
    out = []
    for name in parameter_names(calibrations):
        _, values, sigmas = series(calibrations, name)
        s_first, s_last = sigmas[0], sigmas[-1]
        in_sigma = None
        if len(values) > 1 and s_first and s_last:
            in_sigma = (values[-1] - values[0]) / math.hypot(s_first, s_last)
        out.append(Drift(name, unit_of(name), len(values), values[0], values[-1], values[-1] - values[0],
                         in_sigma, max(values) - min(values)))
    return out


_FORMATS = {"mV/g": ".3f", "mV": ".3f", "arcmin": ".2f", "mm": ".2f"}


def listing_text(serial: str, calibrations: list[StoredCalibration]) -> str:
    """The table of a module's calibrations; stored text is shown escaped (shown.py)."""
    lines = [f"module {shown(serial)}: {len(calibrations)} calibration(s)",
             f"{'id':>4}  {'date (UTC)':<20}  {'method':<8}  {'operator':<16}  {'stand':<12}  {'station':<12}  "
             f"{'software':<9}  duration"]
    for c in calibrations:
        lines.append(f"{c.id:>4}  {shown(c.date_utc):<20}  {shown(c.method):<8}  {shown(c.operator)[:16]:<16}  "
                     f"{shown(c.stand)[:12]:<12}  {shown(c.station or '-')[:12]:<12}  "
                     f"{shown(c.software_version)[:9]:<9}  {c.duration_s:.0f} s")
    return "\n".join(lines)


def drift_text(rows: list[Drift]) -> str:
    lines = [f"{'parameter':<14} {'unit':<7} {'n':>3} {'first':>12} {'last':>12} {'change':>11} "
             f"{'change/sigma':>12} {'spread':>10}"]
    for d in rows:
        sigma = "-" if d.change_in_sigma is None else f"{d.change_in_sigma:+.1f}"
        fmt = _FORMATS.get(d.unit, ".3g")
        lines.append(f"{shown(d.name):<14} {shown(d.unit):<7} {d.count:>3} {d.first:>12{fmt}} {d.last:>12{fmt}} "
                     f"{d.change:>+11{fmt}} {sigma:>12} {d.spread:>10{fmt}}")
    return "\n".join(lines)


def plot_drift(serial: str, calibrations: list[StoredCalibration], names: list[str], out_path) -> Path:
    """One small panel per parameter: value +- sigma against date. matplotlib without pyplot."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.dates import AutoDateLocator, ConciseDateFormatter
    from matplotlib.figure import Figure

    columns = min(3, len(names))
    rows = math.ceil(len(names) / columns)
    fig = Figure(figsize=(4.0 * columns, 2.4 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(f"module {serial}: drift over {len(calibrations)} calibrations")
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, columns, k + 1)
        dates, values, sigmas = series(calibrations, name)
        errors = [s or 0.0 for s in sigmas]
        ax.errorbar(dates, values, yerr=errors, fmt="o-", ms=4, capsize=3, lw=1)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(unit_of(name), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(axis="y", useOffset=False)
        locator = AutoDateLocator(minticks=3, maxticks=7)
        ax.xaxis.set_major_locator(locator)
        ax.xaxis.set_major_formatter(ConciseDateFormatter(locator))
    out_path = Path(out_path)
    image_format = plot_format(out_path)
    if image_format is None:
        raise ValueError(f"{out_path}: not an image file name (use {', '.join(PLOT_FORMATS)})")
    return write_rendered(out_path, lambda out: fig.savefig(out, format=image_format, dpi=110))


PLOT_FORMATS = (".png", ".pdf", ".svg")


def plot_format(path: Path) -> str | None:
    """The image format a plot's file name asks for (png without a suffix); None for a suffix not plotted."""
    suffix = path.suffix.lower() or ".png"
    return suffix[1:] if suffix in PLOT_FORMATS else None
