"""Sharp on a high-DPI screen: an SVG icon drawn at any size, cosmetic pens in every plot."""
from PySide6.QtGui import QPen

from triadcal.app.gui.high_dpi import app_icon
from triadcal.app.gui.plots import EstimatePlots, TracePlots


def test_the_icon_is_drawn_at_every_size(qapp):
    icon = app_icon()
    for size in (16, 64, 256):
        pixmap = icon.pixmap(size, size)
        assert not pixmap.isNull() and pixmap.width() == size  # an SVG: no bitmap scaled up


def test_every_pen_of_the_plots_is_cosmetic(qtbot):
    """A cosmetic pen keeps its width in screen pixels whatever the zoom and the screen's scale."""
    traces, estimates = TracePlots(), EstimatePlots()
    for widget, layout in ((traces, traces.ci), (estimates, estimates.view.ci)):
        qtbot.addWidget(widget)
        pens = [item.opts["pen"] for plot in layout.items for item in plot.items
                if isinstance(getattr(item, "opts", {}).get("pen"), QPen)]
        assert len(pens) >= 7 and all(pen.isCosmetic() for pen in pens)  # at least a curve per channel
