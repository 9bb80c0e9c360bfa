"""The IMU messages a vehicle sends unasked, as the driver's reader thread sees them: which ones
stream from a vehicle that sets no rate (a telemetry router, a log replay, an autopilot that
ignores or refuses MAV_CMD_SET_MESSAGE_INTERVAL), and at what rate, by their own stamps.

The waits are real ones on real bytes, on the host's monotonic clock (as plugins.wire's)."""
from __future__ import annotations

import threading
from collections import deque

import numpy as np

KEEP = 21  # the last stamps of each message: its rate is the median of 20 intervals


class UnaskedStreams:
    def __init__(self):
        self._stamps: dict[int, deque[float]] = {}
        self._arrived = threading.Condition()

    def add(self, message_id: int, t_s: float) -> None:
        """One message arrived, stamped t_s on the vehicle's clock (the reader thread)."""
        with self._arrived:
            self._stamps.setdefault(message_id, deque(maxlen=KEEP)).append(t_s)
            self._arrived.notify_all()

    def first_streaming(self, message_ids: list[int], timeout_s: float) -> int | None:
        """The first of message_ids (in order of preference) that streams: as soon as the first has
        KEEP stamps, else after timeout_s the first with two; None: none of them streams."""
        with self._arrived:
            self._arrived.wait_for(lambda: self._count(message_ids[0]) >= KEEP, timeout_s)
            return next((m for m in message_ids if self._count(m) >= 2), None)

    def rate_hz(self, message_id: int) -> float | None:
        """1 / the median interval of its stamps (robust to the odd message lost); None: they do not advance."""
        with self._arrived:
            steps = np.diff(np.asarray(self._stamps.get(message_id, ()), dtype=float))
        steps = steps[steps > 0]
        return 1.0 / float(np.median(steps)) if len(steps) else None

    def _count(self, message_id: int) -> int:
        return len(self._stamps.get(message_id, ()))
