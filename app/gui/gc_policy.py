"""Python's cyclic garbage collector runs in the GUI thread only.

Automatic collection runs in whichever thread allocates when a threshold is passed. In a
worker thread it may free a reference cycle that holds Qt widgets: their C++ destructors
then take Qt's connection lock and wait for the GIL, while the GUI thread, holding the GIL,
deletes another widget and waits for that lock. Both wait for ever. (Seen: the wizard's Save
job building its report hung `tests/gui/test_wizard.py` and CI; py-spy showed exactly those
two stacks.) pyqtgraph's GarbageCollector turns automatic collection off and collects, by
the same thresholds, on a timer in the GUI thread.
"""
from __future__ import annotations

from pyqtgraph.util.garbage_collector import GarbageCollector

_collector: GarbageCollector | None = None


def collect_in_the_gui_thread(interval_s: float = 1.0) -> None:
    """From the GUI thread, once a QApplication exists; once per process is enough."""
    global _collector
    if _collector is None:
        _collector = GarbageCollector(interval=interval_s)
