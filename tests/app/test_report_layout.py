"""Every page of every kind of report, drawn: no text leaves its table cell or the page, and no
block of text, table or plot lies over another (issue 29: cut method names, headers printed
over each other, a list running off the page)."""
from dataclasses import replace
from itertools import combinations
from unittest import mock

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

from triadcal.app.cli import main
from triadcal.app.report.build import report_pages
from triadcal.app.report.document import Document
from triadcal.app.report.session_report import session_pages
from triadcal.app.report.textfit import text_width_pt, wrap
from triadcal.app.session.multi_module import calibrate_session_folder
from triadcal.estimator.dynamic import DynamicCalibrator
from triadcal.estimator.levelling import StandCorrection
from triadcal.estimator.requirements import stand_requirements
from triadcal.estimator.scalar import calibrate_scalar
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan

TOLERANCE_PX = 0.5


def inside(inner, outer) -> bool:
    return (inner.x0 >= outer.x0 - TOLERANCE_PX and inner.x1 <= outer.x1 + TOLERANCE_PX
            and inner.y0 >= outer.y0 - TOLERANCE_PX and inner.y1 <= outer.y1 + TOLERANCE_PX)


def overlap(a, b) -> bool:
    return min(a.x1, b.x1) - max(a.x0, b.x0) > TOLERANCE_PX and min(a.y1, b.y1) - max(a.y0, b.y0) > TOLERANCE_PX


def layout_problems(fig) -> list[str]:
    """Each text outside its cell or the page, and each pair of blocks drawn over each other."""
    drawn = []
    draw = Text.draw

    def record(text, renderer):
        drawn.append(text)
        return draw(text, renderer)

    FigureCanvasAgg(fig)
    with mock.patch.object(Text, "draw", record):  # a tick label out of the axis' range is there but not drawn
        fig.canvas.draw()  # a table also places its cells when drawn
    renderer = fig.canvas.get_renderer()
    problems = [f"off the page: {text.get_text()!r}" for text in drawn
                if text.get_visible() and text.get_text().strip()
                and not inside(text.get_window_extent(renderer), fig.bbox)]
    blocks = [(f"text {t.get_text()[:40]!r}", t.get_window_extent(renderer)) for t in fig.texts]
    for ax in fig.axes:
        for table in ax.tables:
            blocks.append((f"table at y={ax.get_position().y0:.3f}", table.get_window_extent(renderer)))
            for (row, col), cell in table.get_celld().items():
                text = cell.get_text()
                if text.get_text() and not inside(text.get_window_extent(renderer), cell.get_window_extent(renderer)):
                    problems.append(f"out of its cell ({row}, {col}): {text.get_text()!r}")
        if ax.axison:
            blocks.append((f"plot {ax.get_title(loc='left')!r}", ax.get_tightbbox(renderer)))
    problems += [f"{a} over {b}" for (a, box_a), (b, box_b) in combinations(blocks, 2) if overlap(box_a, box_b)]
    return problems


def all_text(figures) -> str:
    return "\n".join(t.get_text() for fig in figures for t in fig.findobj(Text))


@pytest.fixture(scope="module")
def static_sim():
    rng = np.random.default_rng(31)
    config = with_overrides(preset("table4-exp1", rng), sample_rate_hz=100.0,
                            trajectory=StaticPlan.standard(12, dwell_s=10.0))
    return simulate(config, rng)


@pytest.fixture(scope="module")
def dynamic_sim():
    rng = np.random.default_rng(32)
    config = preset("table4-exp1", rng)
    config = with_overrides(config, sample_rate_hz=200.0, trajectory=replace(config.trajectory, oscillation_s=20.0))
    return simulate(config, rng)


@pytest.fixture(scope="module")
def results(static_sim, dynamic_sim):
    """A real result of every method: static, scalar, dynamic and static corrected by the dynamic run."""
    calibrator = DynamicCalibrator(dynamic_sim.run.meta)
    calibrator.update(dynamic_sim.run.t, dynamic_sim.run.angles_rad, dynamic_sim.run.outputs)
    dynamic = calibrator.result()
    correction = StandCorrection.from_result(dynamic, "dynamic run SN-0042-dynamic-result-of-a-long-name.json")
    return {"static": calibrate_static(static_sim.run), "scalar": calibrate_scalar(static_sim.run),
            "dynamic": dynamic, "corrected": calibrate_static(static_sim.run, correction=correction),
            "track": calibrator.track}


SESSION = {"serial": "SN-0042", "operator": "A. Engineer", "stand": "SDA-15 (virtual)",
           "run_file": "/data/lab/2026/SN-0042-dynamic-run.csv"}


@pytest.mark.parametrize("methods", [["static"], ["scalar"], ["dynamic"], ["corrected"],
                                     ["static", "scalar", "dynamic", "corrected", "truth"]])
def test_no_text_leaves_its_cell_or_the_page_in_a_module_s_report(results, static_sim, dynamic_sim, methods):
    run = static_sim.run if methods == ["static"] or methods == ["scalar"] else dynamic_sim.run
    chosen = [dynamic_sim.truth if m == "truth" else results[m] for m in methods]
    session = {**SESSION, "track": results["track"] if "dynamic" in methods else None}
    figures = report_pages(run, chosen, session=session)
    assert len(figures) >= 4  # title, a page per result, comparison, residuals
    for number, fig in enumerate(figures, 1):
        assert layout_problems(fig) == [], f"page {number}"


def test_no_text_leaves_its_cell_or_the_page_in_a_session_s_report(tmp_path):
    folder = tmp_path / "session"
    assert main(["simulate", "--modules", "4", "--seed", "5", "--out", str(folder),
                 "--rate-hz", "100", "--still-s", "1", "--oscillation-s", "6"]) == 0
    figures = session_pages(calibrate_session_folder(folder, processes=2), stand_requirements(), 2.0,
                            operator="A. Engineer", stand="SDA-15 (virtual)")
    assert len(figures) == 5  # the summary, a page per module
    for number, fig in enumerate(figures, 1):
        assert layout_problems(fig) == [], f"page {number}"


def test_the_run_file_is_named_or_the_line_left_out(results, static_sim):
    with_file = all_text(report_pages(static_sim.run, [results["static"]], session=SESSION)[:1])
    assert "run file" in with_file and "SN-0042-dynamic-run.csv" in with_file and "/data/lab" not in with_file
    without = all_text(report_pages(static_sim.run, [results["static"]])[:1])
    assert "run file" not in without and without.count("not given") == 3  # serial, operator, stand


def test_a_table_longer_than_a_page_goes_on_with_its_header_and_every_row():
    doc = Document("footer")
    doc.page("A long table")
    rows = [["name", "value"], *([f"row {i}", "a value " * (1 + i % 7)] for i in range(120))]
    doc.table(rows, [0.3, 0.7], title="Rows")
    assert len(doc.figures) >= 3
    shown = []
    for fig in doc.figures:
        assert layout_problems(fig) == []
        [table] = [t for ax in fig.axes for t in ax.tables]
        cells = table.get_celld()
        assert cells[0, 0].get_text().get_text() == "name"  # the header on every page
        shown += [cells[r, 0].get_text().get_text() for r in range(1, max(r for r, _ in cells) + 1)]
    assert shown == [row[0] for row in rows[1:]]
    assert all(t.get_text().endswith("(continued)") for fig in doc.figures[1:] for t in fig.texts[1:2])


def test_wrapping_keeps_every_word_and_breaks_a_long_one_at_a_separator():
    text = "see /a/rather/long/path/to/the/session-folder/of/the-lab for the files"
    lines = wrap(text, 90, 8)
    assert len(lines) > 2 and all(text_width_pt(line, 8) <= 90 for line in lines)
    assert "".join(lines).replace(" ", "") == text.replace(" ", "")
    words = text.split()
    for line in lines[:-1]:  # each line ends with a whole word or, inside the path, after a separator
        assert line.split()[-1] in words or line[-1] in "/-", line
    assert wrap("one\ntwo three", 500, 8) == ["one", "two three"]


def test_a_header_too_long_for_its_lines_is_numbered_and_said_in_the_caption():
    doc = Document("footer")
    doc.page("Budget")
    long_name = "delta_psi from the dynamic run SN-0042-dynamic-result.json"
    doc.table([["parameter", long_name, "angle sensors"], ["K_x", "0.1", "0.2"]], [0.5, 0.25, 0.25],
              caption="The parts of u.", header_lines=2)
    [table] = doc.fig.axes[0].tables
    assert [table[0, c].get_text().get_text() for c in range(3)] == ["parameter", "(1)", "angle sensors"]
    caption = "".join(t.get_text() for t in doc.fig.texts).replace("\n", " ")
    assert f"The parts of u. Columns: (1) {long_name}." in caption
    assert layout_problems(doc.fig) == []
