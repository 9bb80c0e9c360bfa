"""Cycles are collected in the GUI thread, never in a worker (app/gui/gc_policy.py says why)."""
import gc
import threading

from triadcal.app.gui import gc_policy


class Cycle:
    def __init__(self):
        self.me = self


def test_a_workers_garbage_waits_for_the_gui_thread(qtbot, window):
    assert not gc.isenabled()  # no automatic collection, in any thread
    assert gc_policy._collector.timer.isActive()  # the GUI thread's timer collects instead
    threshold = gc.get_threshold()[0]
    collected_in = []

    class Watched(Cycle):
        def __del__(self):
            collected_in.append(threading.current_thread() is threading.main_thread())

    def make_garbage():
        Watched()
        for _ in range(3 * threshold):
            Cycle()

    worker = threading.Thread(target=make_garbage)
    worker.start()
    worker.join()
    assert collected_in == []  # the worker passed the threshold three times over and collected nothing
    gc.collect()  # what the timer's check does, here at once
    assert collected_in == [True]
