"""A plot the user zoomed keeps its view while data arrives; a double click makes it follow the data again."""
import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QWheelEvent
from PySide6.QtWidgets import QApplication

from triadcal.app.gui.plots import EstimatePlots, TracePlots
from triadcal.estimator.nominal import DEFAULT_NOMINAL


def samples(t_end: float, rate_hz: float = 100.0) -> np.ndarray:
    """Live buffer rows (t, lambda1, lambda2, rate1, rate2, wx, wy, wz) up to t_end."""
    t = np.arange(0.0, t_end, 1.0 / rate_hz)
    data = np.zeros((len(t), 8))
    data[:, 0] = t
    data[:, 1:5] = np.sin(t)[:, None]
    data[:, 5:] = 1500.0 + 100.0 * np.cos(t)[:, None]
    return data


def shown_range(widget, plot) -> list[float]:
    """x_lo, x_hi, y_lo, y_hi as drawn: the views apply the ranges they were given just before they paint."""
    widget.grab()
    return [x for axis in plot.vb.viewRange() for x in axis]


def centre_of(widget, plot) -> QPoint:
    return widget.mapFromScene(plot.vb.sceneBoundingRect().center())


def wheel_zoom(widget, plot) -> None:
    """One notch of the mouse wheel over the plot, as a user zooms in."""
    at = QPointF(centre_of(widget, plot))
    event = QWheelEvent(at, QPointF(widget.viewport().mapToGlobal(at.toPoint())), QPoint(0, 0), QPoint(0, 120),
                        Qt.NoButton, Qt.NoModifier, Qt.NoScrollPhase, False)
    QApplication.sendEvent(widget.viewport(), event)


def double_click(qtbot, widget, plot) -> None:
    """What a mouse sends for a double click: press, release, double click, release
    (QTest's mouseDClick alone sends only the third)."""
    at = centre_of(widget, plot)
    qtbot.mouseClick(widget.viewport(), Qt.LeftButton, pos=at)
    qtbot.mouseDClick(widget.viewport(), Qt.LeftButton, pos=at)
    qtbot.mouseRelease(widget.viewport(), Qt.LeftButton, pos=at)


@pytest.fixture
def shown(qtbot):
    def show(widget):
        qtbot.addWidget(widget)
        widget.resize(900, 600)
        widget.show()
        qtbot.waitExposed(widget)
        return widget
    return show


def test_streams_keep_the_users_zoom_until_a_double_click(qtbot, shown):
    traces = shown(TracePlots(window_s=60.0))
    outputs = traces.plots[0]
    traces.show_samples(samples(30.0))
    assert shown_range(traces, outputs)[1] == pytest.approx(30.0, abs=0.02)  # following the newest sample
    wheel_zoom(traces, outputs)
    zoomed = shown_range(traces, outputs)
    assert zoomed[1] - zoomed[0] < 29.0  # zoomed in
    traces.show_samples(samples(50.0))  # data arrives: the view stays where the user put it
    assert shown_range(traces, outputs) == pytest.approx(zoomed)
    double_click(qtbot, traces, outputs)
    x_lo, x_hi, y_lo, y_hi = shown_range(traces, outputs)
    assert x_hi == pytest.approx(50.0, abs=0.02) and x_lo == pytest.approx(0.0, abs=0.02)
    assert y_lo < 1400.0 and y_hi > 1600.0  # the whole swing of the outputs again
    traces.show_samples(samples(70.0))  # and it follows the data from here on
    assert shown_range(traces, outputs)[:2] == pytest.approx([10.0, 70.0], abs=0.02)


def track(t_end: float, names):
    """An estimate track converging on 1 % scale-factor error: (t, names, values, sigma)."""
    t = np.arange(0.0, t_end, 0.5)
    K = DEFAULT_NOMINAL.K[0] * 1.01
    values = np.full((len(t), len(names)), np.nan)
    sigma = np.full((len(t), len(names)), np.nan)
    k_x = names.index("K_x")
    values[:, k_x] = K + 0.1 * K / (1.0 + t)
    sigma[:, k_x] = 0.05 * K / (1.0 + t)
    return t, names, values, sigma


def test_estimates_keep_the_users_zoom_until_a_double_click(qtbot, shown):
    plots = shown(EstimatePlots())
    view = plots.view  # the plots' graphics view, inside the tab's header of choices
    names = ["K_x", "W0_x"]
    scale = plots.plots["scale factor dK, %"]
    plots.show_track(*track(20.0, names), DEFAULT_NOMINAL)
    followed = shown_range(view, scale)
    assert 19.5 <= followed[1] < 22.0  # the track, with a little padding
    wheel_zoom(view, scale)
    zoomed = shown_range(view, scale)
    assert zoomed[1] - zoomed[0] < followed[1] - followed[0] and zoomed[3] - zoomed[2] < followed[3] - followed[2]
    plots.show_track(*track(60.0, names), DEFAULT_NOMINAL)
    assert shown_range(view, scale) == pytest.approx(zoomed)
    double_click(qtbot, view, scale)
    x_lo, x_hi, y_lo, y_hi = shown_range(view, scale)
    assert 59.5 <= x_hi < 64.0  # the whole track again
    assert y_lo < 1.0 < y_hi  # with dK x, converging on +1 %, in view
