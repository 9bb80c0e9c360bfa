"""A module's calibrations over time: a table and a drift plot of one chosen parameter.

Self-contained: give it the history database, a SQLite path or a PostgreSQL URL (None: the
default, as `triadcal history`). The database is read when the view is built and on
refresh(): a few rows, opened and closed each time so that no connection outlives the call.
A database that cannot be read (a server down, a damaged file) is said in the status line.
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QHBoxLayout,
    QLabel,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from triadcal.app.history import HistoryError, HistoryStore, StoredCalibration
from triadcal.app.history.drift import parameter_names, series
from triadcal.estimator.results import unit_of

COLUMNS = ("id", "date (UTC)", "method", "operator", "stand", "station", "software", "duration, s")


class HistoryView(QWidget):
    def __init__(self, db=None, parent: QWidget | None = None):
        super().__init__(parent)
        self.db = None if db is None else str(db)
        self.calibrations: list[StoredCalibration] = []
        self.empty_text = ""  # the status without a module: where the history is, or why it cannot be read
        self.module_box = QComboBox()
        self.parameter_box = QComboBox()
        self.status = QLabel()
        self.table = QTableWidget(0, len(COLUMNS))
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.table.setSelectionBehavior(QTableWidget.SelectionBehavior.SelectRows)
        self.table.verticalHeader().setVisible(False)
        self.plot = pg.PlotWidget(axisItems={"bottom": pg.DateAxisItem()})
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        self.curve = self.plot.plot([], [], pen=pg.mkPen("#1f77b4", width=1), symbol="o", symbolSize=7,
                                    symbolBrush="#1f77b4")
        self.error_bars = pg.ErrorBarItem(x=np.zeros(0), y=np.zeros(0), height=np.zeros(0), beam=0.0,
                                          pen=pg.mkPen("#1f77b4"))
        self.plot.addItem(self.error_bars)

        choosers = QHBoxLayout()
        for label, box in (("Module", self.module_box), ("Parameter", self.parameter_box)):
            choosers.addWidget(QLabel(label))
            choosers.addWidget(box, 1)
        layout = QVBoxLayout(self)
        layout.addLayout(choosers)
        layout.addWidget(self.status)
        layout.addWidget(self.table, 1)
        layout.addWidget(self.plot, 2)
        self.module_box.currentTextChanged.connect(self.show_module)
        self.parameter_box.currentTextChanged.connect(self.show_parameter)
        self.refresh()

    def refresh(self) -> None:
        """Re-read the module list (e.g. after a Save), keeping the chosen module if it is still there."""
        previous = self.module_box.currentText()
        try:
            with HistoryStore(self.db) as store:
                serials, self.empty_text = store.serials(), f"no calibrations yet in {store.target}"
        except HistoryError as exc:
            serials, self.empty_text = [], str(exc)
        self.module_box.blockSignals(True)
        self.module_box.clear()
        self.module_box.addItems(serials)
        self.module_box.blockSignals(False)
        if previous in serials:
            self.module_box.setCurrentText(previous)
        self.show_module(self.module_box.currentText())

    def choose_module(self, serial: str) -> None:
        """Show `serial`'s calibrations if the database has any; else keep the current choice."""
        if self.module_box.findText(serial) >= 0:
            self.module_box.setCurrentText(serial)

    def show_module(self, serial: str) -> None:
        self.calibrations, status = [], self.empty_text
        if serial:
            try:
                with HistoryStore(self.db) as store:
                    self.calibrations = store.calibrations(serial)
                status = f"{len(self.calibrations)} calibration(s) of {serial}"
            except HistoryError as exc:
                status = str(exc)
        self.status.setText(status)
        self.table.setRowCount(len(self.calibrations))
        for row, c in enumerate(self.calibrations):
            cells = (str(c.id), c.date_utc, c.method, c.operator, c.stand, c.station or "-", c.software_version,
                     f"{c.duration_s:.0f}")
            for column, text in enumerate(cells):
                self.table.setItem(row, column, QTableWidgetItem(text))
        self.table.resizeColumnsToContents()
        previous = self.parameter_box.currentText()
        names = parameter_names(self.calibrations)
        self.parameter_box.blockSignals(True)
        self.parameter_box.clear()
        self.parameter_box.addItems(names)
        self.parameter_box.blockSignals(False)
        if previous in names:
            self.parameter_box.setCurrentText(previous)
        self.show_parameter(self.parameter_box.currentText())

    def show_parameter(self, name: str) -> None:
        if not name:
            self.curve.setData([], [])
            self.error_bars.setData(x=np.zeros(0), y=np.zeros(0), height=np.zeros(0))
            self.plot.setTitle("")
            return
        dates, values, sigmas = series(self.calibrations, name)
        x = np.array([d.timestamp() for d in dates])
        y = np.array(values)
        self.curve.setData(x, y)
        self.error_bars.setData(x=x, y=y, height=2 * np.array([s or 0.0 for s in sigmas]))
        # The unit goes in the title: a left-axis label overlaps long tick labels such as 1497.6.
        self.plot.setTitle(f"{name}, {unit_of(name)} (± 1 sigma)", size="9pt")


class HistoryDialog(QDialog):
    """The main window's Tools entry: the history view, opened on the session's module."""

    def __init__(self, db_path, serial: str, parent: QWidget | None = None):
        super().__init__(parent)
        self.setWindowTitle(f"Calibration history ({db_path})")
        self.view = HistoryView(db_path, self)
        self.view.choose_module(serial)
        QVBoxLayout(self).addWidget(self.view)
        self.resize(900, 640)
