"""The report's pages as a flow: A4 portrait Figures, each with a title and a numbered footer;
headings, paragraphs, key-value lists and tables go down the page and onto a continuation
page when they would cross the footer. Every text is wrapped to the room it has (textfit), so
none leaves its cell or the page. matplotlib's object-oriented API only, never pyplot.
"""
from __future__ import annotations

from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.table import Table
from matplotlib.transforms import Bbox

from triadcal.estimator.rendered import write_rendered
from triadcal.estimator.requirements import RequirementStatus

from .textfit import POINTS_PER_INCH, block_height_pt, wrap

A4 = (8.27, 11.69)
PAGE_WIDTH_PT, PAGE_HEIGHT_PT = (x * POINTS_PER_INCH for x in A4)
LEFT, RIGHT = 0.07, 0.93
TITLE_TOP = 0.975
FOOTER_Y = 0.02
GAP = 0.012                         # between blocks, fraction of the page height
CELL_PAD_PT = 3.0                   # left and right of a cell's text
CELL_VPAD_PT = 1.5                  # above and below it
NOTE_COLOUR = "#444444"
CAPTION_SIZE = 7.5
# By the status as a table cell shows it (a RequirementStatus is its text).
STATUS_COLOURS: dict[str, str] = {RequirementStatus.PASS: "#c8e6c9", RequirementStatus.FAIL: "#ffcdd2",
                                  RequirementStatus.NOT_OBSERVABLE: "#eeeeee", RequirementStatus.NO_SIGMA: "#fff3c4"}
HEADER_COLOUR = "#dde3ea"


def points(fraction_of_width: float) -> float:
    return fraction_of_width * PAGE_WIDTH_PT


def height(lines: int, size: float) -> float:
    """Lines of text of that size, as a fraction of the page height."""
    return block_height_pt(lines, size) / PAGE_HEIGHT_PT


class Document:
    """The pages so far; `y` is where the next block starts on the last one."""

    def __init__(self, footer: str):
        self.footer = footer
        self.figures: list[Figure] = []
        self.y = 1.0
        self.bottom = 0.0
        self._title = ""

    @property
    def fig(self) -> Figure:
        return self.figures[-1]

    def page(self, title: str) -> Figure:
        fig = Figure(figsize=A4)
        self.figures.append(fig)
        self._title = title
        footer = wrap(f"{self.footer}  ·  page {len(self.figures)}", points(RIGHT - LEFT), 7)
        fig.text(LEFT, FOOTER_Y, "\n".join(footer), fontsize=7, color="#666666", va="bottom", parse_math=False)
        self.bottom = FOOTER_Y + height(len(footer), 7) + GAP
        lines = wrap(title, points(RIGHT - LEFT), 15, bold=True)
        fig.text(LEFT, TITLE_TOP, "\n".join(lines), fontsize=15, weight="bold", va="top", parse_math=False)
        self.y = TITLE_TOP - height(len(lines), 15) - 1.5 * GAP
        return fig

    def room(self, needed: float) -> bool:
        """Make room for a block `needed` high: a continuation page if this one has too little.
        True when a new page was started."""
        if self.y - needed >= self.bottom:
            return False
        self.page(self._title.removesuffix(" (continued)") + " (continued)")
        return True

    def text(self, text: str, *, size: float = 8, color: str | None = None, bold: bool = False,
             indent: str = "", keep: float = 0.0, gap: float = GAP) -> None:
        """A paragraph wrapped to the page; kept on one page with the `keep` high block after it."""
        lines = wrap(text, points(RIGHT - LEFT), size, bold=bold, indent=indent)
        needed = height(len(lines), size)
        self.room(needed + keep)
        self.fig.text(LEFT, self.y, "\n".join(lines), fontsize=size, color=color, va="top",
                      weight="bold" if bold else "normal", parse_math=False)
        self.y -= needed + gap

    def heading(self, text: str, keep: float = 0.0) -> None:
        self.text(text, size=10, bold=True, keep=keep, gap=0.6 * GAP)

    def key_values(self, title: str, pairs: list[tuple[str, str]], key_width: float = 0.29) -> None:
        size, left = 8, LEFT + 0.01
        rows = [(wrap(k, points(key_width - 0.01), size), wrap(v, points(RIGHT - left - key_width), size))
                for k, v in pairs]
        steps = [height(max(len(k), len(v)), size) + 0.45 * GAP for k, v in rows]
        self.heading(title, keep=steps[0] if steps else 0.0)
        for (key, value), step in zip(rows, steps):
            self.room(step)
            self.fig.text(left, self.y, "\n".join(key), fontsize=size, va="top", color="#333333", parse_math=False)
            self.fig.text(left + key_width, self.y, "\n".join(value), fontsize=size, va="top", parse_math=False)
            self.y -= step
        self.y -= GAP

    def table(self, rows: list[list[str]], col_widths: list[float], *, title: str | None = None,
              caption: str | None = None, size: float = 7.5, min_row: float = 0.018,
              status_col: int | None = None, header_lines: int | None = None) -> None:
        """rows[0] is the header, repeated on a continuation page. col_widths: relative widths
        of the columns across the page's width. Each cell's text is wrapped to its column and
        each row is as high as its tallest cell (at least min_row). status_col: the column
        coloured by its verdict. header_lines: a header longer than that many lines is
        numbered, (1), (2), ..., and said in full in the caption."""
        total = sum(col_widths)
        widths = [w / total * (RIGHT - LEFT) for w in col_widths]
        cells = [[wrap(str(text), points(w) - 2 * CELL_PAD_PT, size, bold=r == 0) for text, w in zip(row, widths)]
                 for r, row in enumerate(rows)]
        long = [c for c, lines in enumerate(cells[0]) if header_lines and len(lines) > header_lines]
        if long:
            cells[0] = [[f"({long.index(c) + 1})"] if c in long else lines for c, lines in enumerate(cells[0])]
            legend = "Columns: " + "; ".join(f"({k}) {rows[0][c]}" for k, c in enumerate(long, 1)) + "."
            caption = f"{caption} {legend}" if caption else legend
        heights = [max(min_row, height(max(len(c) for c in row), size) + 2 * CELL_VPAD_PT / PAGE_HEIGHT_PT)
                   for row in cells]
        fills = [[HEADER_COLOUR] * len(rows[0])] + [
            [STATUS_COLOURS.get(text, "white") if c == status_col else "white" for c, text in enumerate(row)]
            for row in rows[1:]]
        # A heading and caption stay on the page of the header and the first row.
        first_rows = sum(heights[:2])
        caption_height = height(len(wrap(caption, points(RIGHT - LEFT), CAPTION_SIZE)), CAPTION_SIZE) + GAP \
            if caption else 0.0
        if title:
            self.heading(title, keep=caption_height + first_rows)
        if caption:
            self.text(caption, size=CAPTION_SIZE, color=NOTE_COLOUR, keep=first_rows)
        start = 1
        while True:
            if self.room(sum(heights[:1] + heights[start:start + 1])) and title:
                self.heading(f"{title} (continued)")
            stop, used = start, heights[0]
            while stop < len(rows) and (stop == start or self.y - used - heights[stop] >= self.bottom):
                used += heights[stop]
                stop += 1
            chunk = [0, *range(start, stop)]
            self._draw_table([cells[r] for r in chunk], [heights[r] for r in chunk], [fills[r] for r in chunk],
                             widths, size)
            self.y -= used + 1.5 * GAP
            start = stop
            if start >= len(rows):
                return

    def _draw_table(self, cells, heights, fills, widths, size) -> None:
        """Rows of wrapped cells as a matplotlib Table filling an Axes of their height."""
        total = sum(heights)
        ax = self.fig.add_axes((LEFT, self.y - total, RIGHT - LEFT, total))
        ax.axis("off")
        table = Table(ax, bbox=Bbox.from_bounds(0, 0, 1, 1))
        table.auto_set_font_size(False)
        for r, (row, h, colours) in enumerate(zip(cells, heights, fills)):
            font = FontProperties(size=size, weight="bold" if r == 0 else "normal")
            for c, (lines, w, colour) in enumerate(zip(row, widths, colours)):
                cell = table.add_cell(r, c, w, h, text="\n".join(lines), loc="left", facecolor=colour,
                                      edgecolor="#b0b0b0", fontproperties=font)
                cell.set_linewidth(0.4)
                cell.PAD = CELL_PAD_PT / points(w)  # a fraction of the cell's width: the same few points in each
                cell.get_text().set_parse_math(False)
        ax.add_table(table)


def save_pdf(figures: list[Figure], out_path, title: str, creator: str) -> None:
    def render(out) -> None:
        with PdfPages(out, metadata={"Title": title, "Creator": creator}) as pdf:
            for fig in figures:
                pdf.savefig(fig)
    write_rendered(out_path, render)
