"""The Results tab shows each method's uncertainty budget: type A, each type-B source with its
sensitivity, and u, as the result holds them (the same rows `calibrate` prints)."""
import numpy as np
import pytest

from triadcal.app.gui.results_panel import ResultsPanel
from triadcal.app.session.comparison import corrected_static
from triadcal.app.session.report_units import absolute_label
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import ARCMIN, StandErrors
from triadcal.estimator.requirements import stand_requirements
from triadcal.estimator.results import unit_of
from triadcal.estimator.simulate import SimulationConfig, Truth, random_triad, simulate
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan


@pytest.fixture(scope="module")
def session_results():
    """Static and dynamic runs on one stand misleveled 20'/-10' (50 Hz, short): both methods and the
    static run corrected by the dynamic run's levelling."""
    rng = np.random.default_rng(4)
    truth = Truth(random_triad(rng), StandErrors(dpsi=20 * ARCMIN, dtheta=-10 * ARCMIN))
    static_run = simulate(SimulationConfig(truth, StaticPlan.standard(12, dwell_s=4.0), sample_rate_hz=50.0),
                          rng).run
    dynamic = calibrate_dynamic(simulate(SimulationConfig(truth, HarmonicLaw(oscillation_s=20.0, ramp_s=10.0),
                                                          sample_rate_hz=50.0), rng).run)
    results = {"static": calibrate_static(static_run), "dynamic": dynamic}
    results["static corrected"] = corrected_static(static_run, dynamic)
    return results, static_run.meta.nominal()


def cells(table):
    return [[table.item(r, c).text() for c in range(table.columnCount())] for r in range(table.rowCount())]


def test_results_tab_shows_every_methods_budget_with_its_type_b_sources(qtbot, session_results):
    results, nominal = session_results
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    panel.show_results(results, nominal, stand_requirements())
    panel.show_results(results, nominal, stand_requirements())   # shown again: the tabs are replaced, not added
    tabs = [panel.views.tabText(i) for i in range(panel.views.count())]
    assert tabs == ["verdicts", "side by side", "u budget: static", "u budget: static corrected",
                    "u budget: dynamic"]
    for index, method in enumerate(("static", "static corrected", "dynamic"), start=2):
        table = panel.views.widget(index).findChild(type(panel.estimates))
        budget = results[method].uncertainty_budget
        expected = budget.rows({n: unit_of(n) for n in budget.parameters})
        # Each parameter by its one display name, in the result's units (K x, W0 x, αx), its key the tooltip.
        expected[1:] = [[absolute_label(row[0]), *row[1:]] for row in expected[1:]]
        header = [table.horizontalHeaderItem(c).text() for c in range(table.columnCount())]
        assert [header, *cells(table)] == expected
        assert table.item(0, 0).toolTip() == next(iter(budget.parameters))
    static_header = [panel.views.widget(2).findChild(type(panel.estimates)).horizontalHeaderItem(c).text()
                     for c in range(5)]
    assert static_header[2:] == ["type A", "levelling dpsi (sens. /arcmin)", "levelling dtheta (sens. /arcmin)"]
    # On the misleveled stand the level reading (20') replaces the 2' spec: dpsi dominates the static
    # gamma_y (seed eq. 6: d(gamma_y) = -dpsi - dlambda2, sensitivity -1); the dynamic run's estimate of
    # the stand's errors shrinks that share in the corrected fit
    static, corrected = (results[m].uncertainty_budget.parameters["gamma_y"] for m in ("static", "static corrected"))
    assert static.type_b[0].sigma_arcmin == pytest.approx(20.0, abs=1.5)
    assert static.type_b[0].sensitivity == pytest.approx(-1.0, abs=0.15)
    assert static.type_b[0].contribution > 3 * static.type_a
    assert corrected.combined < 0.5 * static.combined
    assert static.combined == pytest.approx(results["static"].flat_sigma()["gamma_y"])
