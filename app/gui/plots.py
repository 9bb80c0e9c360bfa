"""Live plots: raw streams (outputs, angles, rates) and estimates converging with ±sigma bands.
A plot the user zoomed or panned keeps that view while data arrives; a double click
hands the tab's plots back to the data (app.gui.plot_zoom).

Both widgets only draw what they are handed; the redraw timer of the owner copies the
data out of the live buffer or the filter's estimate track. Long traces rely on pyqtgraph's
peak downsampling and clip-to-view, set on the PlotItem (addItem would overwrite a
curve's own settings), with the x range set by hand (clip-to-view needs x auto-range off).
"""
from __future__ import annotations

import html
import math
from collections.abc import Collection

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QColor, QPainterPath, QPen
from PySide6.QtWidgets import QComboBox, QGraphicsPathItem, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from triadcal.app.session.report_units import GROUPS, LABELS
from triadcal.estimator.deviation import deviation, deviation_sigma
from triadcal.estimator.nominal import Nominal

from .plot_zoom import ZoomMemory

AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")  # x, y, z
EXTRA_COLOURS = ("#9467bd", "#ff7f0e", "#17becf")
LEFT_AXIS_PX = 64  # an estimate plot's left axis: its tick labels and unit
MAX_POINTS = 400  # points an estimate's curve is drawn with at most (every k-th step and the last)
CONVERGED_FRACTION = 0.25  # estimate plots scale to the last 75 % of the run so far
REGIME_BRUSH = {"I": QColor(120, 120, 120, 28), "II": QColor(255, 190, 60, 28)}
LEGEND_BRUSH = QColor(255, 255, 255, 200)  # translucent: a curve under the legend still shows
SIGMA_TITLE = "sigma"
TIME_AXES = {"each procedure its own scale": True, "one axis of seconds": False}  # EstimatePlots.own_scales
KEY_TEXT = ("<span style='color:#444'>line and band: dynamic filter ± 1σ &nbsp; ● static estimate ± 1σ after each "
            "position &nbsp; dashed: truth (virtual lab)</span>")

pg.setConfigOptions(antialias=False, background="w", foreground="k")


def _colours(count: int):
    return (AXIS_COLOURS + EXTRA_COLOURS)[:count]


def prepare_plot(plot: pg.PlotItem, title: str, y_label: str, legend_columns: int = 1, legend: bool = True) -> None:
    plot.setTitle(title, size="9pt")
    plot.setLabel("left", y_label)
    plot.showGrid(x=True, y=True, alpha=0.25)
    plot.setDownsampling(auto=True, mode="peak")
    plot.setClipToView(True)
    for side in ("left", "bottom"):
        axis = plot.getAxis(side)
        axis.enableAutoSIPrefix(False)  # "deg (x0.001)" and "time (ms)" confuse more than help
        axis.setStyle(maxTickLevel=1)  # major and minor ticks only: a lighter grid, and cheaper to draw
    plot.enableAutoRange(x=False, y=True)
    if not legend:
        return
    # One row per curve at a normal spacing (a negative one stacked wy over wx), on a translucent ground.
    plot.addLegend(offset=(-4, 4), labelTextSize="8pt", colCount=legend_columns, brush=LEGEND_BRUSH,
                   pen=pg.mkPen("#bbb"))


class RegimeMarks:
    """Shaded regime I (still) and regime II (oscillation) spans on a set of plots."""

    def __init__(self, plots):
        self._plots = list(plots)
        self._shown: dict[int, tuple[list, list]] = {}  # per plot: the spans shown and their regions

    def set(self, spans: list[tuple[float, float, str]], plots: Collection | None = None) -> None:
        """The spans on `plots` (all by default): a region that moves repaints its whole plot, so a
        live redraw moves them only on the plots it redraws anyway."""
        for plot in self._plots if plots is None else plots:
            shown, items = self._shown.get(id(plot), ([], []))
            if spans == shown:
                continue
            if [regime for *_, regime in spans] == [regime for *_, regime in shown]:
                # The same regimes, the last one longer (a live run): move the regions, as new items on
                # every plot at every redraw cost more than drawing the curves.
                for region, (start, end, _regime) in zip(items, spans):
                    region.setRegion((start, end))
            else:
                for item in items:
                    plot.removeItem(item)
                items = [self._region(plot, *span) for span in spans]
            self._shown[id(plot)] = (list(spans), items)

    @staticmethod
    def _region(plot, start: float, end: float, regime: str) -> pg.LinearRegionItem:
        region = pg.LinearRegionItem((start, end), movable=False, brush=REGIME_BRUSH.get(regime), pen=pg.mkPen(None))
        region.setZValue(-10)
        label = pg.InfLineLabel(region.lines[0], regime, position=0.96, anchors=[(-0.2, 0), (-0.2, 0)])
        label.setColor("#555")
        plot.addItem(region, ignoreBounds=True)
        return region


class BandFill(QGraphicsPathItem):
    """The shaded ±sigma band between an estimate's upper and lower curves, built in one path from
    the arrays: pg.FillBetweenItem rebuilds its path from both curves' paths on every change of
    either, which took a third of the Estimates tab's redraw."""

    def __init__(self, brush: QColor):
        super().__init__()
        self.setBrush(brush)
        self.setPen(QPen(Qt.PenStyle.NoPen))

    def show(self, t: np.ndarray, upper: np.ndarray, lower: np.ndarray) -> None:
        if len(t) < 2:
            self.clear()
            return
        path = pg.arrayToQPath(np.concatenate([t, t[::-1]]), np.concatenate([upper, lower[::-1]]), connect="all")
        path.closeSubpath()
        self.setPath(path)

    def clear(self) -> None:
        self.setPath(QPainterPath())


class TracePlots(pg.GraphicsLayoutWidget):
    """Outputs (mV), stand angles (deg) and rates (deg/s) over a moving time window."""

    PLOT_COLUMNS = ([5, 6, 7], [1, 2], [3, 4])  # live buffer columns per plot
    CURVE_COLUMNS = (5, 6, 7, 1, 2, 3, 4)

    def __init__(self, window_s: float = 60.0, parent=None):
        super().__init__(parent)
        self.window_s = window_s
        specs = [("accelerometer outputs", "mV", ("wx", "wy", "wz")),
                 ("stand angles (readings)", "deg", ("lambda1", "lambda2")),
                 ("stand rates", "deg/s", ("lambda1'", "lambda2'"))]
        self.plots: list[pg.PlotItem] = []
        self.curves: list[pg.PlotDataItem] = []
        for row, (title, unit, names) in enumerate(specs):
            plot = self.addPlot(row=row, col=0)
            prepare_plot(plot, title, unit, legend_columns=len(names))  # a legend one line high
            plot.getAxis("left").setWidth(64)  # aligned plots, whatever the tick labels
            plot.enableAutoRange(x=False, y=False)  # show_samples sets both ranges itself
            if self.plots:
                plot.setXLink(self.plots[0])
                # The linked time axis is labelled once, at the bottom; the upper ones keep their grid.
                self.plots[-1].getAxis("bottom").setStyle(showValues=False)
            for name, colour in zip(names, _colours(len(names))):
                # No dynamic range limit: it takes the bounds of the whole trace on every redraw.
                self.curves.append(plot.plot(pen=pg.mkPen(colour, width=1), name=name, dynamicRangeLimit=None))
            self.plots.append(plot)
        self.plots[-1].setLabel("bottom", "time", "s")
        self.regimes = RegimeMarks(self.plots)
        self._extent: tuple[float, float, list[tuple[float, float]]] | None = None  # the last frame's data
        self.zoom = ZoomMemory(self, self.plots, self._follow_again)

    def show_samples(self, data: np.ndarray) -> None:
        """Columns of app.session.live_buffer: t, lambda1, lambda2, rate1, rate2, wx, wy, wz.

        Only the window is drawn, peak-decimated for all channels at once to two points
        per pixel column (pyqtgraph's own peak downsampling, per curve, still acts when
        the view is zoomed). Ranges are set by hand and applied once, just before the
        views render: letting each curve find its own bounds costs more than drawing."""
        if len(data) == 0:
            for curve in self.curves:
                curve.clear()
            return
        t = data[:, 0]
        end = float(t[-1])
        start = max(float(t[0]), end - self.window_s)
        data = peak_decimate(data[np.searchsorted(t, start):], max(200, int(self.plots[0].vb.width())))
        t = data[:, 0]
        self._extent = (start, end, [(float(data[:, cols].min()), float(data[:, cols].max()))
                                     for cols in self.PLOT_COLUMNS])
        self._follow(force=False)
        for curve, col in zip(self.curves, self.CURVE_COLUMNS):
            curve.setData(t, data[:, col], skipFiniteCheck=True)

    def _follow(self, force: bool) -> None:
        """The window's time span (linked: all plots or none) and each plot's y, where not zoomed."""
        if self._extent is None:
            return
        start, end, y_spans = self._extent
        # update=False: the views apply the new ranges once, just before they render.
        if not self.zoom.any_zoomed:
            self.plots[0].setXRange(start, max(end, start + 1e-3), padding=0.0, update=False)
        for plot, (lo, hi) in zip(self.plots, y_spans):
            if self.zoom.follows(plot):
                set_y_span(plot, lo, hi, force, flat_margin=1.0)

    def _follow_again(self) -> None:
        for plot in self.plots:
            plot.enableAutoRange(x=False, y=False)  # undo the auto-range button: ranges are set here
        self._follow(force=True)


def peak_decimate(data: np.ndarray, columns: int) -> np.ndarray:
    """Rows (t, channels...) reduced to the max and min of each of `columns` bins, so that
    every peak survives; unchanged when there are fewer than four rows per bin."""
    ds = len(data) // columns
    if ds < 4:
        return data
    n = len(data) // ds
    blocks = data[len(data) - n * ds:].reshape(n, ds, data.shape[1])  # bins aligned on the newest sample
    out = np.empty((2 * n, data.shape[1]))
    out[0::2], out[1::2] = blocks.max(axis=1), blocks.min(axis=1)
    out[0::2, 0], out[1::2, 0] = blocks[:, 0, 0], blocks[:, -1, 0]
    return out


class EstimatePlots(QWidget):
    """The seed's Figs. 6-11 live, both methods on the same axes: each group of the dynamic
    filter's estimates with its ±1-sigma band over time, the static method's estimates as
    points with 1-sigma error bars at the time each position completed, and one group's sigma
    curves on a log scale against the level the requirement asks of them. Optional truth lines
    for the virtual lab.

    A static procedure lasts ten times a dynamic one: by default each keeps its own time scale
    (the dynamic's on the bottom axis, the static's on the top one, both the plot's width);
    the engineer may put both on one axis of seconds instead."""

    redraw_requested = Signal()  # the view changed what it shows: draw the track again

    def __init__(self, parent=None):
        super().__init__(parent)
        self.time_axes = QComboBox()
        self.time_axes.addItems(list(TIME_AXES))
        self.time_axes.setToolTip("a static procedure lasts far longer than a dynamic one: give each its own time "
                                  "scale (dynamic below, static above), or put both on one axis of seconds")
        self.sigma_group = QComboBox()
        self.sigma_group.addItems(list(GROUPS))
        self.sigma_group.setToolTip("the group whose 1-sigma curves the last plot shows")
        key = QLabel(KEY_TEXT)
        key.setTextFormat(Qt.RichText)
        key.setWordWrap(True)  # the window may be narrower than the key's one line
        key.setMinimumWidth(120)
        header = QHBoxLayout()
        header.setContentsMargins(4, 2, 4, 0)
        for widget in (QLabel("time axes"), self.time_axes, QLabel("σ of"), self.sigma_group):
            header.addWidget(widget)
        header.addSpacing(12)
        header.addWidget(key, 1)
        self.view = pg.GraphicsLayoutWidget()
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(header)
        layout.addWidget(self.view, 1)

        self.plots: dict[str, pg.PlotItem] = {}
        self.curves: dict[str, tuple[pg.PlotDataItem, pg.PlotDataItem, pg.PlotDataItem]] = {}
        self.static_points: dict[str, tuple[pg.ScatterPlotItem, pg.ErrorBarItem]] = {}
        self.sigma_curves: dict[str, pg.PlotDataItem] = {}
        self.fills: dict[str, BandFill] = {}
        self._truth_lines: list = []
        self._truths: dict[str, tuple[float]] = {}  # kept in view by show_track
        self._static_extent: dict[str, tuple[float, float]] = {}  # likewise
        self._spans: dict[str, list[float]] = {}  # the dynamic estimates' y span per group, last drawn
        self._planned = {"static": 0.0, "dynamic": 0.0}  # the procedures' planned durations, s
        self._track_end = 0.0  # the last time of each kind drawn, s
        self._static_data: tuple = (np.empty(0), [], np.empty((0, 0)), np.empty((0, 0)), None)
        self._required: dict[str, float] = {}  # U = k u <= required: sigma's line at required / k
        self._axes_shown: tuple | None = None  # what _label_time_axes last set
        cells = list(GROUPS.items()) + [(SIGMA_TITLE, ())]
        for index, (title, names) in enumerate(cells):
            plot = self.view.addPlot(row=index // 3, col=index % 3)
            prepare_plot(plot, "", "", legend=False)
            plot.setTitle(keyed_title(title, names), size="9pt")
            # A fixed width: tick labels that grow or shrink as a band converges re-lay out the whole grid.
            plot.getAxis("left").setWidth(LEFT_AXIS_PX)
            plot.enableAutoRange(x=False, y=title not in GROUPS)  # x by _fit_x, estimates' y by _fit_y
            self.plots[title] = plot
            for name, colour in zip(names, _colours(len(names))):
                band_pen = pg.mkPen(QColor(colour).lighter(150), width=1)
                upper = plot.plot(pen=band_pen)
                lower = plot.plot(pen=band_pen)
                fill = QColor(colour)
                fill.setAlpha(40)
                self.fills[name] = BandFill(fill)
                plot.addItem(self.fills[name], ignoreBounds=True)
                centre = plot.plot(pen=pg.mkPen(colour, width=1))
                self.curves[name] = (centre, upper, lower)
                bars = pg.ErrorBarItem(x=np.empty(0), y=np.empty(0), pen=pg.mkPen(colour, width=1.5), beam=0.0)
                points = pg.ScatterPlotItem(symbol="o", size=7, pen=pg.mkPen("k", width=0.8), brush=colour)
                plot.addItem(bars)
                plot.addItem(points)
                self.static_points[name] = (points, bars)
        self.sigma_plot = self.plots[SIGMA_TITLE]
        self.sigma_plot.setLogMode(y=True)
        self.sigma_plot.setLabel("left", "σ")
        self._sigma_line = pg.InfiniteLine(angle=0, pen=pg.mkPen("#555", width=1, style=Qt.DashLine),
                                           label="required / k", labelOpts={"position": 0.85, "color": "#555"})
        self.sigma_plot.addItem(self._sigma_line, ignoreBounds=True)
        self._sigma_line.hide()
        for names in GROUPS.values():
            for name, colour in zip(names, _colours(len(names))):
                self.sigma_curves[name] = self.sigma_plot.plot(pen=pg.mkPen(colour, width=1))
        self.regimes = RegimeMarks(list(self.plots.values()))
        self.zoom = ZoomMemory(self.view, list(self.plots.values()), self._follow_again)
        self.time_axes.currentTextChanged.connect(self._axes_chosen)
        self.sigma_group.currentTextChanged.connect(self._sigma_group_picked)
        self._sigma_group_chosen(self.sigma_group.currentText())
        self._label_time_axes()

    @property
    def own_scales(self) -> bool:
        return TIME_AXES[self.time_axes.currentText()]

    def set_plan(self, static_s: float | None, dynamic_s: float | None) -> None:
        """The planned durations of the procedures: each one's scale spans its whole run."""
        self._planned = {"static": static_s or 0.0, "dynamic": dynamic_s or 0.0}

    def set_requirement(self, required: dict[str, float | None], k: float) -> None:
        """Each parameter's required accuracy (report units): its sigma must fall to required / k."""
        wanted = {name: r / k for name, r in required.items() if r is not None}
        if wanted != self._required:  # a title set again re-lays out the grid: only on a change
            self._required = wanted
            self._sigma_group_chosen(self.sigma_group.currentText())

    def clear_estimates(self) -> None:
        """No track: every curve empty (the plots themselves stay)."""
        for curves in self.curves.values():
            for curve in curves:
                curve.clear()
        for fill in self.fills.values():
            fill.clear()
        for curve in self.sigma_curves.values():
            curve.clear()
        self._track_end = 0.0

    def show_track(self, t: np.ndarray, names: list[str], values: np.ndarray, sigma: np.ndarray,
                   nominal: Nominal, groups: Collection[str] = tuple(GROUPS)) -> None:
        """The filter's estimate track: times (k,), flat names (p), values and sigmas (k, p) with NaN
        where a value is not (yet) estimated; drawn in `groups` (their titles) only, the others as they were."""
        if len(t) == 0:
            self.clear_estimates()
            self._fit_x()
            self._fit_y({})
            return
        self._track_end = float(t[-1])
        kept = thinned(len(t))
        t, values, sigma = t[kept], values[kept], sigma[kept]
        index = {name: i for i, name in enumerate(names)}
        recent = converged(t)
        spans = {title: span for title, span in self._spans.items() if title not in groups}
        for title in groups:
            for name in GROUPS[title]:
                if name not in index:
                    continue
                v = column_to_display(name, values[:, index[name]], nominal, deviation)
                s = column_to_display(name, sigma[:, index[name]], nominal, deviation_sigma)
                band = show_band(self.curves[name], t, v, s, self.fills[name])
                if self.sigma_curves[name].isVisible():  # the chosen group's only: the others are hidden
                    positive = band & (s > 0)
                    self.sigma_curves[name].setData(t[positive], s[positive])
                widen(spans.setdefault(title, [np.inf, -np.inf]), v, s, recent & band)
        self._fit_x(self._plots_of(groups))
        self._fit_y(spans, groups)

    def show_regimes(self, spans: list[tuple[float, float, str]], groups: Collection[str] = tuple(GROUPS)) -> None:
        """The regimes' spans on the plots of `groups` (and on the sigma plot when it shows one of them)."""
        self.regimes.set(spans, [self.plots[title] for title in self._plots_of(groups)])

    def _plots_of(self, groups: Collection[str]) -> list[str]:
        return [*groups, *([SIGMA_TITLE] if self.sigma_group.currentText() in groups else [])]

    def show_static(self, t: np.ndarray, names: list[str], values: np.ndarray, sigma: np.ndarray,
                    nominal: Nominal) -> None:
        """The static method's estimates after each completed position (same layout as show_track;
        NaN rows where the positions so far did not yet determine the model)."""
        self._static_data = (t, names, values, sigma, nominal)
        index = {name: i for i, name in enumerate(names)}
        self._static_extent = {}
        x = t * self._static_scale(t)
        for name, (points, bars) in self.static_points.items():
            if name not in index or len(t) == 0:
                points.clear()
                bars.setData(x=np.empty(0), y=np.empty(0), height=np.empty(0))
                continue
            v = column_to_display(name, values[:, index[name]], nominal, deviation)
            s = column_to_display(name, sigma[:, index[name]], nominal, deviation_sigma)
            shown = np.isfinite(v) & np.isfinite(s)
            points.setData(x[shown], v[shown])
            bars.setData(x=x[shown], y=v[shown], height=2 * s[shown])
            if shown.any():
                # The latest point decides the range: the earlier ones come from fewer positions.
                last = np.flatnonzero(shown)[-1]
                self._static_extent[name] = (float(v[last] - s[last]), float(v[last] + s[last]))
        self._label_time_axes()

    def _static_scale(self, t: np.ndarray) -> float:
        """x per static second: 1 on one shared axis; else the static run spans the dynamic's width."""
        static_span = max(self._planned["static"], float(t[-1]) if len(t) else 0.0)
        dynamic_span = max(self._planned["dynamic"], self._track_end)
        if not self.own_scales or static_span <= 0 or dynamic_span <= 0:
            return 1.0
        return dynamic_span / static_span

    def _x_span(self) -> float:
        static_t = self._static_data[0]
        static_end = float(static_t[-1]) * self._static_scale(static_t) if len(static_t) else 0.0
        planned_static = self._planned["static"] * self._static_scale(static_t)
        return max(self._track_end, self._planned["dynamic"], static_end, planned_static, 1.0)

    def _fit_x(self, titles: Collection[str] | None = None) -> None:
        """The time axis of the plots titled (all by default): a plot whose range moves is repainted whole."""
        span = self._x_span()
        for title, plot in self.plots.items():
            if (titles is None or title in titles) and self.zoom.follows(plot):
                plot.setXRange(0.0, span, padding=0.02, update=False)

    def _label_time_axes(self) -> None:
        """Bottom: the dynamic's seconds; top, with scales of their own: the static's seconds."""
        static_t = self._static_data[0]
        has_static = len(static_t) > 0 or self._planned["static"] > 0
        has_dynamic = self._track_end > 0 or self._planned["dynamic"] > 0
        scale = self._static_scale(static_t)
        top = self.own_scales and has_static and has_dynamic
        bottom = "dynamic procedure's time" if top else "time since the procedure's start"
        if (top, bottom, scale) == self._axes_shown:
            return  # a label or an axis set again re-lays out the whole grid of plots: only on a change
        self._axes_shown = (top, bottom, scale)
        for plot in self.plots.values():
            plot.setLabel("bottom", bottom, "s")
            plot.showAxis("top", top)
            if top:
                axis = plot.getAxis("top")
                axis.setScale(1.0 / scale)
                axis.enableAutoSIPrefix(False)
                plot.setLabel("top", "static procedure's time", "s")

    def _axes_chosen(self, _text: str) -> None:
        if self._static_data[4] is not None:
            self.show_static(*self._static_data)
        self._label_time_axes()
        self._fit_x()
        self._fit_y(self._spans)

    def _sigma_group_picked(self, title: str) -> None:
        self._sigma_group_chosen(title)
        self.redraw_requested.emit()  # the newly shown curves are drawn from the track

    def _sigma_group_chosen(self, title: str) -> None:
        names = GROUPS[title]
        for name, curve in self.sigma_curves.items():
            curve.setVisible(name in names)
        self.sigma_plot.setTitle(keyed_title(f"σ of {title}", names), size="9pt")
        levels = {self._required[n] for n in names if n in self._required}
        if len(levels) == 1 and next(iter(levels)) > 0:
            # In log mode a line's position is in the view's log10 units.
            self._sigma_line.setValue(math.log10(next(iter(levels))))
            self._sigma_line.show()
        else:
            self._sigma_line.hide()

    def _follow_again(self) -> None:
        for title, plot in self.plots.items():
            plot.enableAutoRange(x=False, y=title not in GROUPS)
        self._fit_x()
        self._fit_y(self._spans)

    def _fit_y(self, spans: dict[str, list[float]], titles: Collection[str] = tuple(GROUPS)) -> None:
        """y ranges of the estimate groups titled: the dynamic spans with the static estimates and the truth."""
        self._spans = spans
        for title, group in GROUPS.items():
            if title not in titles or not self.zoom.follows(self.plots[title]):
                continue
            extra = [x for name in group for x in (*self._truths.get(name, ()), *self._static_extent.get(name, ()))]
            lo, hi = spans.get(title, (np.inf, -np.inf))
            if extra:
                lo, hi = min(lo, *extra), max(hi, *extra)
            set_y_span(self.plots[title], lo, hi)

    def show_truth(self, truth: dict[str, float | None], nominal: Nominal) -> None:
        """Dashed lines at the true values (virtual lab)."""
        for plot, line in self._truth_lines:
            plot.removeItem(line)
        self._truth_lines = []
        self._truths = {}
        for title, names in GROUPS.items():
            for name, colour in zip(names, _colours(len(names))):
                value = deviation(name, truth.get(name), nominal)
                if value is None:
                    continue
                self._truths[name] = (value,)
                line = pg.InfiniteLine(value, angle=0, pen=pg.mkPen(colour, width=1, style=Qt.DashLine))
                self.plots[title].addItem(line)
                self._truth_lines.append((self.plots[title], line))


def keyed_title(title: str, names) -> str:
    """A plot's title with each curve's name in its colour: a key that never covers the data."""
    keys = " ".join(f'<span style="color:{colour}">{html.escape(LABELS[name])}</span>'
                    for name, colour in zip(names, _colours(len(names))))
    return f"{html.escape(title)}&nbsp;&nbsp;{keys}" if keys else html.escape(title)


def thinned(n: int) -> np.ndarray:
    """Indices of every k-th of n steps, the last one always among them, at most about MAX_POINTS:
    the estimates are smooth, and eight modules' three curves of 2500 steps took 55 ms to paint."""
    step = max(1, -(-n // MAX_POINTS))
    return np.unique(np.append(np.arange(0, n, step), n - 1)) if n else np.arange(0)


def converged(t: np.ndarray) -> np.ndarray:
    """The later part of a track, which the estimates' y ranges follow: the first seconds'
    estimates start from the prior, hundreds of times wider than the converged bands, and would
    flatten them."""
    recent: np.ndarray = t >= t[0] + CONVERGED_FRACTION * (t[-1] - t[0])
    return recent


def show_band(curves: tuple[pg.PlotDataItem, pg.PlotDataItem, pg.PlotDataItem], t: np.ndarray, v: np.ndarray,
              s: np.ndarray, fill: BandFill | None = None) -> np.ndarray:
    """An estimate's (centre, upper, lower) curves, and its shaded band if given: v where finite,
    v ± s where both are; returns the latter mask."""
    centre, upper, lower = curves
    finite = np.isfinite(v)
    centre.setData(t[finite], v[finite])
    band = finite & np.isfinite(s)
    t_band, above, below = t[band], (v + s)[band], (v - s)[band]
    upper.setData(t_band, above)
    lower.setData(t_band, below)
    if fill is not None:
        fill.show(t_band, above, below)
    return band


def widen(span: list[float], v: np.ndarray, s: np.ndarray, shown: np.ndarray) -> None:
    """span [lo, hi] widened to hold v ± s where `shown`."""
    if shown.any():
        span[0] = min(span[0], float(np.min((v - s)[shown])))
        span[1] = max(span[1], float(np.max((v + s)[shown])))


def set_y_span(plot: pg.PlotItem, lo: float, hi: float, force: bool = False, flat_margin: float = 1e-3) -> None:
    """y from lo to hi with a margin of a tenth, if both are finite; kept as it is while the data stay
    inside and fill at least half of it: a y axis that changes every frame is re-ticked and re-labelled
    every frame, which costs more than the curves."""
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return
    (view_lo, view_hi) = plot.vb.viewRange()[1]
    span = hi - lo
    if not force and view_lo <= lo and hi <= view_hi and span >= 0.5 * (view_hi - view_lo):
        return
    margin = 0.1 * span if span > 1e-9 else flat_margin
    plot.setYRange(lo - margin, hi + margin, padding=0.0, update=False)


def column_to_display(name, column, nominal, convert) -> np.ndarray:
    out = np.full(len(column), np.nan)
    finite = np.isfinite(column)
    if finite.any():
        # The conversions are affine per name: apply them to the finite part at once.
        zero = convert(name, 0.0, nominal)
        one = convert(name, 1.0, nominal)
        out[finite] = zero + (one - zero) * column[finite]
    return out
