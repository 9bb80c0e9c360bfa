"""Text fitted to a width: measured with matplotlib's Agg renderer (the font metrics the PDF
backend uses too), wrapped at spaces; a word wider than the width alone is broken, after a
path or name separator where it has one.
"""
from __future__ import annotations

from functools import lru_cache

from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties

POINTS_PER_INCH = 72
# Glyph widths differ by a hair between resolutions (hinting): wrap a little short of the width.
SAFETY = 0.97
BREAK_AFTER = "/\\_-,.;"


@lru_cache(maxsize=1)
def _renderer() -> RendererAgg:
    return RendererAgg(1, 1, POINTS_PER_INCH)


@lru_cache(maxsize=65536)
def text_width_pt(text: str, size: float, bold: bool = False) -> float:
    prop = FontProperties(size=size, weight="bold" if bold else "normal")
    width, _, _ = _renderer().get_text_width_height_descent(text, prop, ismath=False)
    return width


@lru_cache(maxsize=256)
def block_height_pt(lines: int, size: float) -> float:
    """The height of `lines` lines of text as a Text artist lays them out."""
    fig = Figure(dpi=POINTS_PER_INCH)
    canvas = FigureCanvasAgg(fig)
    text = fig.text(0, 0, "\n".join(["Ågjpl|"] * max(lines, 1)), fontsize=size)
    return text.get_window_extent(canvas.get_renderer()).height


def wrap(text: str, width_pt: float, size: float, *, bold: bool = False, indent: str = "") -> list[str]:
    """The lines of `text` (its own line breaks kept), none wider than width_pt; continuation
    lines start with `indent`."""
    def fits(line: str) -> bool:
        return text_width_pt(line, size, bold) <= width_pt * SAFETY

    lines: list[str] = []
    for paragraph in text.split("\n"):
        line, prefix = "", ""
        for word in paragraph.split():
            joined = f"{line} {word}" if line else prefix + word
            if fits(joined):
                line = joined
                continue
            if line:
                lines.append(line)
                prefix = indent
            line = prefix + word
            while not fits(line) and len(line) > len(prefix) + 1:
                cut = _cut(line, len(prefix) + 1, fits)
                lines.append(line[:cut])
                line = prefix + line[cut:]
        lines.append(line)
    return lines


def _cut(line: str, least: int, fits) -> int:
    """Where to break a line too wide: after the last separator that fits, else the last character."""
    end = least
    while end < len(line) and fits(line[:end + 1]):
        end += 1
    separator = max(line.rfind(c, least, end) for c in BREAK_AFTER)
    return separator + 1 if separator >= least else end
