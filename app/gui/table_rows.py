"""Read-only result tables: one look for the results panel's tables, rows coloured by verdict."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QHeaderView, QTableWidget, QTableWidgetItem

from triadcal.estimator.requirements import RequirementStatus

PASS, FAIL = QColor("#1b7f3b"), QColor("#b00020")
STATUS_COLOURS = {RequirementStatus.PASS: PASS, RequirementStatus.FAIL: FAIL,
                  RequirementStatus.NOT_OBSERVABLE: FAIL}


def make_table(headers: Sequence[str]) -> QTableWidget:
    table = QTableWidget(0, len(headers))
    table.setHorizontalHeaderLabels(list(headers))
    table.verticalHeader().setVisible(False)
    table.setEditTriggers(QTableWidget.NoEditTriggers)
    table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeToContents)
    table.horizontalHeader().setStretchLastSection(True)
    table.setAlternatingRowColors(True)
    return table


def set_row(table: QTableWidget, cells: Sequence[str], colours: Mapping[int, QColor | None] | None = None,
            tooltips: Mapping[int, str] | None = None) -> None:
    """Append a row; `colours` and `tooltips` by column."""
    row = table.rowCount()
    table.insertRow(row)
    for col, text in enumerate(cells):
        item = QTableWidgetItem(text)
        colour = (colours or {}).get(col)
        if colour is not None:
            item.setForeground(QBrush(colour))
        if tooltips and col in tooltips:
            item.setToolTip(tooltips[col])
        table.setItem(row, col, item)
