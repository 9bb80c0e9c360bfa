"""A small engine for the engine process's tests: spawned workers import it by this module's name."""
import os
import threading

import numpy as np

from triadcal.app.session.job_listener import check_abort


class ToyEngine:
    def __init__(self, gain: float):
        self.gain = gain
        self.closed_file = None

    def scaled(self, listener, value: float) -> float:
        listener.on_phase("scaling")
        listener.on_message(f"scaling {value}")
        return self.gain * value

    def stream(self, listener, chunks: int) -> int:
        """Samples and progress in many small calls: they arrive merged, nothing lost."""
        for k in range(chunks):
            t = np.arange(10) + 10 * k
            listener.on_samples(t, np.zeros((10, 2)), np.ones((10, 3)))
            listener.on_progress(k + 1, chunks)
        return chunks * 10

    def until_aborted(self, listener) -> None:
        started = threading.Event()
        listener.on_message("waiting")
        while True:
            check_abort(listener)
            started.wait(0.01)

    def fails(self, listener) -> None:
        raise ValueError("the file x.csv has no column t_s\nsecond line")

    def dies(self, listener) -> None:
        os._exit(3)
