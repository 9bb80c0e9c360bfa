"""Plots that follow the data until the user zooms or pans one, and follow again on a double click.

pyqtgraph turns a view's auto-range off when the mouse zooms or pans it, but the live plots
set their ranges themselves on every frame, which would undo the user's view at once; so
they ask `ZoomMemory.follows(plot)` before they set a range.
"""
from __future__ import annotations

from collections.abc import Callable

import pyqtgraph as pg


class ZoomMemory:
    """Which plots of one GraphicsLayoutWidget the user zoomed or panned. A double click
    anywhere on the widget, or a plot's auto-range button, hands all of them back to the
    data (`on_reset` sets their ranges again)."""

    def __init__(self, widget: pg.GraphicsLayoutWidget, plots: list[pg.PlotItem], on_reset: Callable[[], None]):
        self._zoomed: set[pg.PlotItem] = set()
        self._on_reset = on_reset
        for plot in plots:
            plot.vb.sigRangeChangedManually.connect(lambda _mask, p=plot: self._zoomed.add(p))
            plot.autoBtn.clicked.connect(lambda _button: self.reset())  # the "A" a zoomed plot shows
        widget.scene().sigMouseClicked.connect(self._on_click)

    def follows(self, plot: pg.PlotItem) -> bool:
        return plot not in self._zoomed

    @property
    def any_zoomed(self) -> bool:
        return bool(self._zoomed)

    def reset(self) -> None:
        self._zoomed.clear()
        self._on_reset()

    def _on_click(self, event) -> None:
        if event.double():
            event.accept()
            self.reset()
