"""The latest samples of a live run, written by a worker and copied out by the redraw timer.

Qt-free and thread-safe: the acquisition thread appends blocks, the GUI thread takes a
copy in time order at its own pace (never a view of the buffer the writer reuses).
"""
from __future__ import annotations

import threading

import numpy as np

# Columns: t, lambda1, lambda2 (deg), rate1, rate2 (deg/s), wx, wy, wz (mV).
COLUMNS = ("t_s", "lambda1_deg", "lambda2_deg", "rate1_deg_s", "rate2_deg_s", "wx_mV", "wy_mV", "wz_mV")


class LiveBuffer:
    def __init__(self, capacity: int):
        if capacity < 2:
            raise ValueError(f"a live buffer needs room for at least 2 samples, not {capacity}")
        self._data = np.zeros((capacity, len(COLUMNS)))
        self._count = 0  # samples ever written
        self._last: np.ndarray | None = None  # t, lambda1, lambda2 of the last sample, for rates
        self._lock = threading.Lock()
        self.version = 0  # bumps on every change, so the redraw timer skips idle frames

    @property
    def capacity(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        with self._lock:
            self._count = 0
            self._last = None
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
        # Rates by backward differences, continued across blocks from the last sample.
        previous = self._last if self._last is not None else rows[0, :3]
        history = np.vstack([previous, rows[:, :3]])
        dt = np.diff(history[:, 0])
        dt[dt <= 0] = np.inf
        rows[:, 3:5] = np.diff(history[:, 1:3], axis=0) / dt[:, None]
        rows = rows[-self.capacity:]
        with self._lock:
            start = (self._count + n - len(rows)) % self.capacity  # older rows of a huge block dropped
            first = min(len(rows), self.capacity - start)
            self._data[start:start + first] = rows[:first]
            self._data[:len(rows) - first] = rows[first:]
            self._count += n
            self._last = rows[-1, :3].copy()
            self.version += 1

    def snapshot(self) -> np.ndarray:
        """A copy of the held samples in time order, shape (m, 8)."""
        with self._lock:
            if self._count <= self.capacity:
                return self._data[:self._count].copy()
            start = self._count % self.capacity
            return np.vstack([self._data[start:], self._data[:start]])
