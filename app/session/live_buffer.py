"""The latest samples of a live run, written by a worker and copied out by the redraw timer.

Qt-free and thread-safe: the acquisition thread appends blocks, the GUI thread takes a
copy in time order at its own pace (never a view of the buffer the writer reuses).
"""
from __future__ import annotations

import threading

import numpy as np

# Columns: t, lambda1, lambda2 (deg), rate1, rate2 (deg/s), wx, wy, wz (mV).
COLUMNS = ("t_s", "lambda1_deg", "lambda2_deg", "rate1_deg_s", "rate2_deg_s", "wx_mV", "wy_mV", "wz_mV")
# The rates are differences over this span, not from sample to sample: the angles at the
# sample times are interpolated between readings (100 Hz on the simulated stand), so
# sample-to-sample differences are a staircase with a step per reading. Over two reading
# intervals they are piecewise linear instead, lagging by half the span.
RATE_SPAN_S = 0.02


class LiveBuffer:
    def __init__(self, capacity: int):
        if capacity < 2:
            raise ValueError(f"a live buffer needs room for at least 2 samples, not {capacity}")
        self._data = np.zeros((capacity, len(COLUMNS)))
        self._count = 0  # samples ever written
        self._tail = np.empty((0, 3))  # t, lambda1, lambda2 of the last RATE_SPAN_S, for rates across blocks
        self._lock = threading.Lock()
        self.version = 0  # bumps on every change, so the redraw timer skips idle frames

    @property
    def capacity(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        with self._lock:
            self._count = 0
            self._tail = np.empty((0, 3))
            self.version += 1

    def append(self, t_s: np.ndarray, angles_rad: np.ndarray, outputs: np.ndarray) -> None:
        """One block: t (n,), angle readings (n, 2) in rad, outputs (n, 3)."""
        n = len(t_s)
        if n == 0:
            return
        rows = np.empty((n, len(COLUMNS)))
        rows[:, 0] = t_s
        rows[:, 1:3] = np.degrees(angles_rad)
        rows[:, 5:8] = outputs
        # Backward differences over RATE_SPAN_S (fewer samples at the start), continued across blocks.
        history = np.vstack([self._tail, rows[:, :3]])
        newest = np.arange(len(self._tail), len(history))
        oldest = np.minimum(np.searchsorted(history[:, 0], rows[:, 0] - RATE_SPAN_S - 1e-9), newest)
        dt = history[newest, 0] - history[oldest, 0]
        dt[dt <= 0] = np.inf
        rows[:, 3:5] = (history[newest, 1:3] - history[oldest, 1:3]) / dt[:, None]
        tail = history[np.searchsorted(history[:, 0], history[-1, 0] - RATE_SPAN_S - 1e-9):]
        rows = rows[-self.capacity:]
        with self._lock:
            start = (self._count + n - len(rows)) % self.capacity  # older rows of a huge block dropped
            first = min(len(rows), self.capacity - start)
            self._data[start:start + first] = rows[:first]
            self._data[:len(rows) - first] = rows[first:]
            self._count += n
            self._tail = tail
            self.version += 1

    def snapshot(self) -> np.ndarray:
        """A copy of the held samples in time order, shape (m, 8)."""
        with self._lock:
            if self._count <= self.capacity:
                return self._data[:self._count].copy()
            start = self._count % self.capacity
            return np.vstack([self._data[start:], self._data[:start]])
