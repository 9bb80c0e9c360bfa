"""A preallocated ring buffer of rows: the acquisition thread writes, the GUI's redraw timer copies out."""
from __future__ import annotations

import threading

import numpy as np


class RingBuffer:
    """The latest `capacity` rows of `width` floats; thread-safe; reads return copies."""

    def __init__(self, capacity: int, width: int):
        if capacity <= 0 or width <= 0:
            raise ValueError(f"a ring buffer needs a positive capacity and width, got {capacity} x {width}")
        self._data = np.full((capacity, width), np.nan)
        self._lock = threading.Lock()
        self._next = 0  # where the next row goes
        self.total = 0  # rows ever written

    @property
    def capacity(self) -> int:
        return len(self._data)

    def __len__(self) -> int:
        return min(self.total, self.capacity)

    def append(self, rows: np.ndarray) -> None:
        rows = np.asarray(rows, float).reshape(-1, self._data.shape[1])[-self.capacity:]
        n = len(rows)
        with self._lock:
            first = min(n, self.capacity - self._next)
            self._data[self._next:self._next + first] = rows[:first]
            self._data[:n - first] = rows[first:]
            self._next = (self._next + n) % self.capacity
            self.total += n

    def copy_out(self, last: int | None = None) -> np.ndarray:
        """The latest `last` rows (all held rows by default), oldest first, as a new array."""
        with self._lock:
            held = min(self.total, self.capacity)
            n = held if last is None else max(0, min(last, held))
            start = (self._next - n) % self.capacity
            if start + n <= self.capacity:
                return self._data[start:start + n].copy()
            return np.vstack([self._data[start:], self._data[:self._next]])

    def clear(self) -> None:
        with self._lock:
            self._next = self.total = 0
