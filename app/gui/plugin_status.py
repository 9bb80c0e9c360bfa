"""The plugin status list: every plugin with its devices, version and status (failures shown)."""
from __future__ import annotations

from PySide6.QtGui import QBrush, QColor
from PySide6.QtWidgets import QTreeWidget, QTreeWidgetItem

from triadcal.plugins.manager import PluginState, PluginStatus

COLUMNS = ("plugin", "devices", "version", "status")


class PluginStatusList(QTreeWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.setHeaderLabels(COLUMNS)
        self.setRootIsDecorated(False)
        self.setAlternatingRowColors(True)

    def show_statuses(self, statuses: list[PluginStatus]) -> None:
        self.clear()
        for s in statuses:
            item = QTreeWidgetItem([s.name, ", ".join(s.devices) or "-", s.version or "-", s.status])
            if not s.loaded:
                item.setForeground(3, QBrush(QColor("#b00020" if s.state is PluginState.FAILED else "#777")))
                item.setToolTip(3, s.error or s.status)
            self.addTopLevelItem(item)
        for col in range(len(COLUMNS)):
            self.resizeColumnToContents(col)
