"""Both methods live in the virtual lab: the static estimate after every position, drawn beside the
dynamic filter's curves on the same axes, with the truth; the results shown once; the run order chosen."""
import numpy as np
import pytest
from PySide6.QtCore import Qt

from triadcal.app.gui.results_panel import ResultsPanel
from triadcal.app.gui.virtual_lab import VirtualLabDialog
from triadcal.estimator.deviation import deviation


def test_virtual_lab_shows_both_methods_converging_live(qtbot, window):
    controller = window.controller
    controller.settings.static_first = False  # the engineer's choice: dynamic first
    log = []
    controller.log.connect(log.append)
    lab = VirtualLabDialog(controller, window)
    qtbot.addWidget(lab)
    lab.rate.setValue(200.0)
    lab.dwell.setValue(8.0)
    # Generous: both procedures, twelve static re-fits and the live filter take minutes on a loaded machine.
    # The lab's chain of jobs (connect, read the level, calibrate): its end is the calibration's, or a failure.
    with qtbot.waitSignal(controller.job_finished, timeout=300_000,
                          check_params_cb=lambda name, ok, message: name == "calibration" or not ok) as blocker:
        qtbot.mouseClick(lab.run_button, Qt.LeftButton)
    assert blocker.args[1], blocker.args[2]
    started = [line for line in log if line.endswith("procedure: started")]
    assert started == ["dynamic procedure: started", "static procedure: started"]

    # The static estimate after each of the 12 positions, at the time it completed: K_x once +x and -x
    # are seen, K_z once -z is (the 6th), nothing after the first.
    plan = controller.settings.static_plan
    static = controller.static_estimates
    t, names, values, sigma = static.arrays()
    assert list(t) == pytest.approx([end for _, end in plan.dwell_intervals()])
    k_x, k_z = names.index("K_x"), names.index("K_z")
    assert np.isnan(values[0, k_x]) and np.all(np.isfinite(values[1:, k_x]))
    assert np.all(np.isnan(values[:5, k_z])) and np.all(np.isfinite(values[5:, k_z]))
    final = controller.session.results["static"]
    assert values[-1, k_x] == pytest.approx(final.flat()["K_x"], rel=1e-6)
    assert sigma[-1, k_x] == pytest.approx(final.flat_sigma()["K_x"], rel=1e-6)

    # Drawn: points with error bars beside the dynamic curves in the same plot, and the truth there too.
    window.tabs.setCurrentWidget(window.estimate_plots)
    window.redraw(force=True)
    plots = window.estimate_plots
    nominal = controller.settings.nominal
    points, bars = plots.static_points["K_x"]
    x, y = points.getData()
    # Each procedure its own time scale: the static run spans the dynamic's width, its seconds on the top axis.
    scale = controller.settings.dynamic_law.duration_s / plan.duration_s
    assert len(x) == 11 and x[-1] == pytest.approx(t[-1] * scale)
    assert plots.plots["scale factor dK, %"].getAxis("top").scale == pytest.approx(1 / scale)
    assert y[-1] == pytest.approx(deviation("K_x", final.flat()["K_x"], nominal))
    assert bars.opts["height"][-1] == pytest.approx(2 * 100 * final.flat_sigma()["K_x"] / nominal.K[0])
    centre = plots.curves["K_x"][0]
    plot = plots.plots["scale factor dK, %"]
    assert points in plot.items and centre in plot.items and len(centre.getData()[0]) > 100
    truth = controller.session.results["truth"].flat()
    assert any(getattr(item, "value", lambda: None)() == pytest.approx(deviation("K_x", truth["K_x"], nominal))
               for item in plot.items)
    # Both converge on the truth: the static K within 5 sigma of it, the dynamic one too.
    dynamic = controller.session.results["dynamic"]
    for result in (final, dynamic):
        assert abs(result.flat()["K_x"] - truth["K_x"]) < 5 * result.flat_sigma()["K_x"]
    # The y range shows both methods and the truth.
    lo, hi = plot.vb.viewRange()[1]
    assert lo < y[-1] < hi and lo < deviation("K_x", truth["K_x"], nominal) < hi
    # The results once: one results panel in the whole window.
    assert len(window.findChildren(ResultsPanel)) == 1


def test_run_step_shows_each_procedure_with_its_finish(qtbot, window):
    from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan

    controller = window.controller
    controller.settings.static_plan = StaticPlan.standard(6, dwell_s=8.0)
    controller.settings.dynamic_law = HarmonicLaw()
    run = window.wizard.page_by_name("run")
    run.initializePage()
    assert list(run.bars) == ["static", "dynamic"]
    run.order.setCurrentText("dynamic first")
    assert controller.settings.methods() == ("dynamic", "static") and list(run.bars) == ["dynamic", "static"]
    controller.instant = False  # the predicted finish is wall-clock time: only in real time
    controller.progress.emit("dynamic procedure", 40.0, 100.0, "s")
    assert run.bars["dynamic"].value() == 400
    assert run.finish_labels["dynamic"].text().startswith("60 s left, ends at about ")
    assert run.finish_labels["static"].text().startswith("waiting, ends at about ")
