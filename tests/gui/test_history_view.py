"""The history view: a module's calibrations in the table and a parameter's drift in the plot."""
from dataclasses import replace
from datetime import UTC, datetime

import numpy as np
import pytest

from triadcal.app.gui.history_view import HistoryDialog, HistoryView
from triadcal.app.history import HistoryStore
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord
from triadcal.estimator.model import MISALIGNMENT_NAMES
from triadcal.estimator.results import CalibrationResult, ParameterSet, parameter_set_from_model
from triadcal.estimator.simulate import random_triad

SIGMA = ParameterSet(K_mV_per_g=(0.02,) * 3, W0_mV=(0.1,) * 3, misalignment_arcmin={n: 0.4 for n in MISALIGNMENT_NAMES})


def store_module(store, serial, years, w0_step_mV):
    triad = random_triad(np.random.default_rng(1))
    for k, year in enumerate(years):
        drifted = replace(triad, W0=triad.W0 + np.array([0.0, 0.0, k * w0_step_mV]))
        result = CalibrationResult("dynamic", parameter_set_from_model(drifted, with_nonlinearity=False), SIGMA, 90, 9)
        store.add(CalibrationFile(result, CalibrationRecord(serial, "op", "SDA-15", f"{year}-03-01T09:00:00Z", "0.1")))
    return triad


@pytest.fixture
def db(history_db):
    """Two modules' calibrations, on either backend."""
    with HistoryStore(history_db) as store:
        triad = store_module(store, "SN-A", [2024, 2022, 2023], 0.5)
        store_module(store, "SN-B", [2025], 0.0)
    return history_db, triad


def test_table_lists_the_chosen_module_oldest_first(qtbot, db):
    path, _ = db
    view = HistoryView(path)
    qtbot.addWidget(view)
    assert [view.module_box.itemText(i) for i in range(view.module_box.count())] == ["SN-A", "SN-B"]
    assert view.table.rowCount() == 3
    assert [view.table.item(r, 1).text()[:4] for r in range(3)] == ["2022", "2023", "2024"]
    view.module_box.setCurrentText("SN-B")
    assert view.table.rowCount() == 1


def test_plot_shows_the_drift_of_the_chosen_parameter(qtbot, db):
    path, triad = db
    view = HistoryView(path)
    qtbot.addWidget(view)
    view.parameter_box.setCurrentText("W0_z")
    x, y = view.curve.getData()
    years = [datetime(year, 3, 1, 9, tzinfo=UTC).timestamp() for year in (2022, 2023, 2024)]
    np.testing.assert_allclose(x, years)
    # stored in the order 2024, 2022, 2023 with steps 0, 1, 2: by date the steps are 1, 2, 0
    np.testing.assert_allclose(y, triad.W0[2] + 0.5 * np.array([1, 2, 0]))
    np.testing.assert_allclose(view.error_bars.opts["height"], 2 * 0.1)
    assert "W0_z, mV" in view.plot.plotItem.titleLabel.text


def test_an_empty_database_says_so_and_a_later_save_shows_up_on_refresh(qtbot, history_db):
    view = HistoryView(history_db)
    qtbot.addWidget(view)
    assert view.table.rowCount() == 0 and "no calibrations yet" in view.status.text()
    with HistoryStore(history_db) as store:
        store_module(store, "SN-C", [2026], 0.0)
    view.refresh()
    assert view.module_box.currentText() == "SN-C" and view.table.rowCount() == 1


def test_the_tools_menu_shows_the_history_of_the_sessions_module(qtbot, window, db):
    path, _ = db
    window.controller.history_db = path
    window.controller.settings.serial = "SN-B"
    tools = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Tools")
    entry = next(a for a in tools.actions() if "history" in a.text())
    entry.trigger()
    dialog = window.findChild(HistoryDialog)
    assert dialog.isVisible() and dialog.view.module_box.currentText() == "SN-B"
    assert dialog.view.table.rowCount() == 1 and "1 calibration(s) of SN-B" in dialog.view.status.text()


def test_a_server_that_cannot_be_reached_is_said_in_the_status_line(qtbot, tmp_path):
    view = HistoryView(f"postgresql://lab@/history?host={tmp_path}")
    qtbot.addWidget(view)
    assert view.table.rowCount() == 0 and view.module_box.count() == 0
    assert "the server is unreachable" in view.status.text()
