"""The Qt application: main window, wizard, live plots. Nothing outside app/gui imports it."""
import os

# pyqtgraph tries PyQt6 first; this app runs on PySide6 only.
os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")
