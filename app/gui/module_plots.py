"""One parameter across every module of a multi-module session, live: each module's estimate
with its ±1-sigma band on one plot. A module's own parameters show how the modules differ
(the lever arm with their places on the platter); the stand's rows are the session's fused
estimate, the same for every module."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from triadcal.app.session.report_units import DISPLAYED, LABELS, UNITS
from triadcal.estimator.deviation import deviation, deviation_sigma
from triadcal.estimator.nominal import Nominal

from .plot_zoom import ZoomMemory
from .plots import CONVERGED_FRACTION, column_to_display, prepare_plot

Track = tuple[np.ndarray, list[str], np.ndarray, np.ndarray]  # EstimateTrack.arrays()
NO_SESSION = "a multi-module session's live estimates show here, one parameter across its modules"
# Points a curve is drawn with at most (every k-th step and the last): eight modules' three
# curves of 2500 steps took 55 ms to paint on this machine, and the estimates are smooth.
MAX_POINTS = 400


class ModulePlots(QWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.parameter = QComboBox()
        for name in DISPLAYED:
            self.parameter.addItem(f"{LABELS[name]}, {UNITS[name]}", name)
        self.parameter.setToolTip("the parameter shown for every module")
        self.status = QLabel(NO_SESSION)
        self.view = pg.PlotWidget()
        self.plot = self.view.getPlotItem()
        prepare_plot(self.plot, "", "", legend_columns=4)
        self.plot.setLabel("bottom", "time since the procedure's start", "s")
        self.plot.enableAutoRange(x=True, y=False)   # y: the later part of the run (_redraw)
        self.zoom = ZoomMemory(self.view, [self.plot], self._redraw)
        self.curves: dict[str, tuple[pg.PlotDataItem, pg.PlotDataItem, pg.PlotDataItem]] = {}
        self._items: list = []
        self._tracks: dict[str, Track] = {}
        self._nominal: Nominal | None = None
        self.parameter.currentIndexChanged.connect(self._parameter_chosen)
        top = QHBoxLayout()
        top.addWidget(QLabel("parameter"))
        top.addWidget(self.parameter)
        top.addWidget(self.status, 1)
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        layout.addWidget(self.view, 1)
        self._title()

    @property
    def name(self) -> str:
        return str(self.parameter.currentData())

    def set_modules(self, serials: list[str]) -> None:
        """A curve and band per module of the session now running; none: no session."""
        for item in self._items:
            self.plot.removeItem(item)
        self.plot.legend.clear()
        self._items, self.curves, self._tracks = [], {}, {}
        for k, serial in enumerate(serials):
            colour = pg.intColor(k, hues=max(len(serials), 1), values=1, maxValue=200)
            # Thin solid lines only: a FillBetweenItem rebuilds its path on every change of either
            # line, and wide or dashed pens are slow to draw; eight modules so held the event loop
            # 130-190 ms (p99) live.
            faint = QColor(colour)
            faint.setAlpha(70)     # the band's lines behind the estimate's
            band_pen = pg.mkPen(faint, width=1)
            upper, lower = pg.PlotDataItem(pen=band_pen), pg.PlotDataItem(pen=band_pen)
            centre = pg.PlotDataItem(pen=pg.mkPen(colour, width=1), name=serial)
            for item in (upper, lower, centre):
                self.plot.addItem(item)
                self._items.append(item)
            self.curves[serial] = (centre, upper, lower)
        self.status.setText(f"{len(serials)} modules" if serials else NO_SESSION)

    def show_tracks(self, tracks: dict[str, Track], nominal: Nominal) -> None:
        """Each module's estimate track (EstimateTrack.arrays()), in report units."""
        self._tracks, self._nominal = tracks, nominal
        self._redraw()

    def _parameter_chosen(self) -> None:
        self._title()
        self._redraw()

    def _redraw(self) -> None:
        name = self.name
        lo, hi = np.inf, -np.inf
        for serial, (centre, upper, lower) in self.curves.items():
            track = self._tracks.get(serial)
            if track is None or self._nominal is None or name not in track[1]:
                centre.clear(), upper.clear(), lower.clear()
                continue
            t, names, values, sigma = track
            shown = _thinned(len(t))
            column = names.index(name)
            t = t[shown]
            v = column_to_display(name, values[shown, column], self._nominal, deviation)
            s = column_to_display(name, sigma[shown, column], self._nominal, deviation_sigma)
            finite = np.isfinite(v)
            centre.setData(t[finite], v[finite])
            band = finite & np.isfinite(s)
            upper.setData(t[band], (v + s)[band])
            lower.setData(t[band], (v - s)[band])
            # As the estimate plots: the first seconds start from the prior and would flatten the rest.
            shown = band & (t >= t[0] + CONVERGED_FRACTION * (t[-1] - t[0])) if len(t) else band
            if shown.any():
                lo, hi = min(lo, float(np.min((v - s)[shown]))), max(hi, float(np.max((v + s)[shown])))
        if np.isfinite(lo) and np.isfinite(hi) and self.zoom.follows(self.plot):
            margin = 0.1 * (hi - lo) or 1e-3
            self.plot.setYRange(lo - margin, hi + margin, padding=0.0)

    def _title(self) -> None:
        name = self.name
        self.plot.setTitle(f"{LABELS[name]} of every module, ± 1σ", size="9pt")
        self.plot.setLabel("left", UNITS[name])


def _thinned(n: int) -> np.ndarray:
    """Indices of every k-th of n steps, the last one always among them, at most about MAX_POINTS."""
    step = max(1, -(-n // MAX_POINTS))
    return np.unique(np.append(np.arange(0, n, step), n - 1)) if n else np.arange(0)
