"""Sharp on high-DPI screens: Qt's scale factor passed through unrounded (a 150 % screen draws at
1.5, not 2), the application's icon as SVG (drawn at every size), and the plots' pens cosmetic
(pyqtgraph's mkPen default: one device-independent pixel wide at any zoom and any scale)."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication, QIcon

from triadcal.resources import resource_dir

ICON = resource_dir("icons") / "triadcal.svg"


def pass_scale_through() -> None:
    """Must run before the QApplication exists: the policy is read when it starts."""
    QGuiApplication.setHighDpiScaleFactorRoundingPolicy(Qt.HighDpiScaleFactorRoundingPolicy.PassThrough)


def app_icon() -> QIcon:
    return QIcon(str(ICON))
