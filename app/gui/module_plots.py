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
from .plots import column_to_display, converged, prepare_plot, set_y_span, show_band, thinned, widen

Track = tuple[np.ndarray, list[str], np.ndarray, np.ndarray]  # EstimateTrack.arrays()
NO_SESSION = "a multi-module session's live estimates show here, one parameter across its modules"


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
            # Thin solid lines only, cheaper to paint: a FillBetweenItem rebuilds its path on every
            # change of either line, and wide or dashed pens are slow to draw. (Live, eight modules
            # still hold the event loop 110-190 ms at p99: docs/multi_module.md section 4.)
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
        span = [np.inf, -np.inf]
        for serial, curves in self.curves.items():
            track = self._tracks.get(serial)
            if track is None or self._nominal is None or name not in track[1]:
                for curve in curves:
                    curve.clear()
                continue
            t, names, values, sigma = track
            kept = thinned(len(t))
            column = names.index(name)
            t = t[kept]
            v = column_to_display(name, values[kept, column], self._nominal, deviation)
            s = column_to_display(name, sigma[kept, column], self._nominal, deviation_sigma)
            band = show_band(curves, t, v, s)
            if len(t):
                widen(span, v, s, band & converged(t))
        if self.zoom.follows(self.plot):
            set_y_span(self.plot, *span)

    def _title(self) -> None:
        name = self.name
        self.plot.setTitle(f"{LABELS[name]} of every module, ± 1σ", size="9pt")
        self.plot.setLabel("left", UNITS[name])

