"""What the report's pages show: the verdict and budget tables' rows, and the convergence and
residual plots, each drawn on a page of the Document (matplotlib's object API only, never pyplot).
"""
from __future__ import annotations

import numpy as np
from matplotlib.ticker import NullLocator

from triadcal.app.session.report_units import GROUPS, label
from triadcal.estimator.uncertainty import UncertaintyBudget

from .content import ConvergenceTrack, Residuals, Verdict
from .document import NOTE_COLOUR, Document

AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")
PLOT_TITLE_ROOM = 0.02      # above a plot grid's top: its first row's titles
PLOTS_BOTTOM = 0.08         # the last row's tick labels and axis label stay above the footer
MAX_CURVE_POINTS = 600


def fmt(value: float | None, unit: str) -> str:
    if value is None:
        return "-"
    if unit == "1/g":
        return f"{value:.2e}"
    if unit == "%":
        return f"{value:.4f}"
    if unit == "mg":
        return f"{value:.3f}"
    return f"{value:.2f}"


def verdict_rows(vs: list[Verdict], with_truth: bool) -> list[list[str]]:
    header = ["parameter", "unit", "deviation", "u", "U = k·u ≤ required", "verdict"]
    if with_truth:
        header.insert(4, "error vs truth")
    rows = [header]
    for v in vs:
        need = "" if v.required is None else f"{fmt(v.expanded, v.unit)} ≤ {fmt(v.required, v.unit)}"
        row = [label(v.name), v.unit, fmt(v.value, v.unit), fmt(v.sigma, v.unit), need, v.status]
        if with_truth:
            row.insert(4, fmt(v.error, v.unit))
        rows.append(row)
    return rows


def budget_table_rows(budget: UncertaintyBudget, vs: list[Verdict]) -> list[list[str]]:
    """The budget in the verdicts' deviation units: type A, each source's share, u. A source's
    header names its 1-sigma, so the zeros' stated sigma reads beside the readings' own."""
    scale = {v.name: v.sigma / s for v in vs if v.sigma and (s := _combined(budget, v.name))}
    sources = budget.sources()
    sigma = {s.source: f"{s.sigma_arcmin:.3g}" + ("'" if s.unit == "arcmin" else f" {s.unit}")
             for p in reversed(budget.parameters.values()) for s in p.type_b}
    rows = [["parameter", "unit", "type A", *(f"{s} ({sigma[s]})" for s in sources), "u"]]
    for v in vs:
        part = budget.parameters.get(v.name)
        if part is None or v.name not in scale:
            continue
        k = scale[v.name]
        shares = {s.source: s.contribution * k for s in part.type_b}
        rows.append([label(v.name), v.unit, fmt(part.type_a * k, v.unit),
                     *(fmt(shares.get(s), v.unit) for s in sources), fmt(v.sigma, v.unit)])
    return rows


def _combined(budget: UncertaintyBudget, name: str) -> float | None:
    part = budget.parameters.get(name)
    return None if part is None or part.combined == 0 else part.combined


def convergence_page(doc: Document, track: ConvergenceTrack, source: str) -> None:
    """Estimates with ±sigma bands and the sigmas themselves, like the seed's Figs. 6-11.

    The track is in deviation units (ConvergenceTrack.in_deviation_units).
    """
    fig = doc.page("Convergence of the dynamic estimate")
    doc.text(source + "\nGrey band: regime I (still), then regime II (oscillation). The value axes "
             "show the last 70 % of the run; the start is off scale.", color=NOTE_COLOUR)
    groups = list(GROUPS.items())
    grid = fig.add_gridspec(len(groups), 2, left=0.09, right=0.97, top=doc.y - PLOT_TITLE_ROOM, bottom=PLOTS_BOTTOM,
                            hspace=0.55, wspace=0.28)
    # A few hundred points per curve are all a printed page resolves; the full track would
    # make a slow, multi-megabyte PDF.
    every = max(1, len(track.t) // MAX_CURVE_POINTS)
    t = track.t[::every]
    still = track.still[::every]
    settled = t >= t[0] + 0.3 * (t[-1] - t[0])
    still_end = t[still].max() if still.any() else None
    colours = AXIS_COLOURS + ("#9467bd", "#ff7f0e", "#17becf")
    for row, (title, names) in enumerate(groups):
        value_ax, sigma_ax = fig.add_subplot(grid[row, 0]), fig.add_subplot(grid[row, 1])
        low, high = [], []
        for k, name in enumerate(n for n in names if n in track.values):
            v, s = track.values[name][::every], track.sigma.get(name)
            s = None if s is None else s[::every]
            if np.all(np.isnan(v)):
                continue
            value_ax.plot(t, v, color=colours[k], lw=0.9, label=label(name))
            band = np.zeros_like(v) if s is None else s
            if s is not None:
                value_ax.fill_between(t, v - s, v + s, color=colours[k], alpha=0.15, lw=0)
                sigma_ax.semilogy(t, s, color=colours[k], lw=0.9, label=label(name))
            low.append(np.nanmin((v - band)[settled]))
            high.append(np.nanmax((v + band)[settled]))
        if low:
            pad = 0.1 * max(max(high) - min(low), 1e-9)
            value_ax.set_ylim(min(low) - pad, max(high) + pad)
        sigma_ax.yaxis.set_minor_locator(NullLocator())  # log minor ticks cost more to draw than they say
        for ax in (value_ax, sigma_ax):
            if still_end is not None:
                ax.axvspan(t[0], still_end, color="#999999", alpha=0.15, lw=0)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3, lw=0.5)
        value_ax.set_title(title, fontsize=8.5, loc="left")
        sigma_ax.set_title("1-sigma", fontsize=8.5, loc="left")
        sigma_ax.legend(fontsize=6, ncol=3, loc="upper right", frameon=False)  # the sigmas fall: the corner is free
        if row == len(groups) - 1:
            value_ax.set_xlabel("t, s", fontsize=8)
            sigma_ax.set_xlabel("t, s", fontsize=8)


def residual_page(doc: Document, items: list[tuple[str, Residuals]], plots_per_page: int) -> None:
    fig = doc.page("Residuals: measured minus modelled outputs")
    doc.text("Each method's model driven by this run's angle readings (with its own levelling errors "
             "and lever arm where it has them).\nStatic runs: one point per dwell (dwell mean); dynamic "
             "runs: 1-s means.", color=NOTE_COLOUR)
    # Always a grid of plots_per_page rows, so that plots keep their size on a page with fewer.
    grid = fig.add_gridspec(plots_per_page, 1, left=0.09, right=0.66, top=doc.y - PLOT_TITLE_ROOM,
                            bottom=PLOTS_BOTTOM, hspace=0.45)
    for row, (title, res) in enumerate(items):
        ax = fig.add_subplot(grid[row, 0])
        noise = float(res.noise_mg.max())
        ax.axhspan(-2 * noise, 2 * noise, color="#999999", alpha=0.2, lw=0,
                   label=f"±2 sigma of white noise ({2 * noise:.2f} mg)")
        for i, axis in enumerate("xyz"):
            label = f"{axis}: RMS {res.rms_mg[i]:.2f} mg per sample"
            if res.per_dwell:
                ax.plot(res.t, res.mg[:, i], "o-", ms=3.5, lw=0.7, color=AXIS_COLOURS[i], label=label)
            else:
                ax.plot(res.t, res.mg[:, i], lw=0.8, color=AXIS_COLOURS[i], label=label)
        ax.axhline(0, color="black", lw=0.5)
        ax.set_title(title, fontsize=9, loc="left")
        ax.set_ylabel("mg", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, lw=0.5)
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
        ax.set_xlabel("t, s", fontsize=8)
