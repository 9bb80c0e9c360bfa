"""The acquisition stream: raw device blocks in, aligned chunks out.

Both devices stamp their blocks on the host's one time base (the DeviceContext clock).
The stream moves them to run time (t - t0, t0 = the start of the trajectory), holds each
accelerometer sample until angle readings bracket it, interpolates the angles to its
time (app.acquisition.interpolate) and hands out `Chunk`s to its subscribers (the
recording's caller, the live dynamic filter, the GUI's live buffer). Sequence gaps arrive as the
blocks' `lost` counts and are totalled. Each stream's stamps are checked first
(app.acquisition.stamps, the export's checks too): jumps, reversals and repeats repaired or
dropped, and counted.

Samples before the first angle reading or after `end_s` have no angle to pair with
and are counted in `unpaired`, never emitted.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from triadcal.plugins.api import AngleBlock, OutputBlock, on_every_sample

from .interpolate import AngleTrack
from .stamps import StampChecker, StampCounts

# A sample at the trajectory's very end, rounded by the clock's arithmetic, still belongs to it.
END_SLACK_S = 1e-6
EXTRA_COLUMNS = 4  # beside the outputs: the temperature and the gyro's three


@dataclass(frozen=True)
class Chunk:
    """Aligned samples: run times (n,), angle readings at those times (n, 2) in rad, outputs (n, 3)
    (or the stream's columns, 3 per triad), the module's temperature (n,) and an IMU's gyro (n, 3)
    in deg/s where every sample has one, else None.
    lost_* count the samples lost on the links since the previous chunk."""

    t_s: np.ndarray
    angles_rad: np.ndarray
    outputs: np.ndarray
    unit: str = "mV"
    lost_angles: int = 0
    lost_outputs: int = 0
    temp_C: np.ndarray | None = None
    gyro_dps: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.t_s)


@dataclass(frozen=True)
class StreamTotals:
    samples: int
    lost_angles: int
    lost_outputs: int
    unpaired: int
    rejected_angles: int
    stamps: dict[str, StampCounts]  # "angles", "outputs": readings repaired and dropped for their stamps


class AcquisitionStream:
    def __init__(self, t0_s: float, *, end_s: float = np.inf, unit: str = "mV", columns: int = 3):
        self.t0_s = float(t0_s)
        self.end_s = float(end_s)
        self.unit = unit
        self.columns = columns  # 3 a triad (a module serving several: AccelerometerModule.output_columns)
        self._track = AngleTrack()
        # The temperature and the gyro travel as EXTRA_COLUMNS more output columns (NaN where a block
        # has none), so the stamp checks repair or drop them with their sample.
        self._angle_stamps, self._output_stamps = StampChecker(2), StampChecker(columns + EXTRA_COLUMNS)
        self._pending_t = np.empty(0)
        self._pending_w = np.empty((0, columns + EXTRA_COLUMNS))
        self._subscribers: list[Callable[[Chunk], None]] = []
        self._lock = threading.Lock()
        self._lost_angles = self._lost_outputs = 0  # since the last chunk
        self.samples = self.lost_angles = self.lost_outputs = self.unpaired = 0
        self.last_t_s = np.nan  # run time of the newest aligned sample

    def subscribe(self, callback: Callable[[Chunk], None]) -> None:
        self._subscribers.append(callback)

    def feed_angles(self, block: AngleBlock) -> list[Chunk]:
        with self._lock:
            self._lost_angles += block.lost
            self.lost_angles += block.lost
            self._track.push(*self._angle_stamps.feed(np.asarray(block.t_s, float) - self.t0_s, block.angles_rad,
                                                      block.lost, block.t_received_s))
            chunk = self._pair()
        return self._publish(chunk)

    def feed_outputs(self, block: OutputBlock) -> list[Chunk]:
        with self._lock:
            self._lost_outputs += block.lost
            self.lost_outputs += block.lost
            outputs = np.asarray(block.outputs, float).reshape(-1, self.columns)
            temp = np.full(len(outputs), np.nan) if block.temp_C is None else np.asarray(block.temp_C, float)
            gyro = np.full((len(outputs), 3), np.nan) if block.gyro_dps is None else np.asarray(block.gyro_dps, float)
            outputs = np.column_stack([outputs, temp, gyro])
            self._hold(*self._output_stamps.feed(np.asarray(block.t_s, float) - self.t0_s, outputs, block.lost,
                                                 block.t_received_s))
            chunk = self._pair()
        return self._publish(chunk)

    def finish(self) -> StreamTotals:
        """No more data: the readings the stamp checks held are decided and paired (the last
        chunk published); what is still waiting for an angle reading is unpaired."""
        with self._lock:
            self._track.push(*self._angle_stamps.finish())
            self._hold(*self._output_stamps.finish())
            chunk = self._pair()
        self._publish(chunk)
        with self._lock:
            self.unpaired += len(self._pending_t)
            self._pending_t, self._pending_w = np.empty(0), np.empty((0, self.columns + EXTRA_COLUMNS))
        return self.totals()

    def totals(self) -> StreamTotals:
        return StreamTotals(self.samples, self.lost_angles, self.lost_outputs, self.unpaired,
                            self._track.rejected,
                            {"angles": self._angle_stamps.counts, "outputs": self._output_stamps.counts})

    def _hold(self, t: np.ndarray, outputs: np.ndarray) -> None:
        """Samples wait here for the angle readings that bracket them."""
        self._pending_t = np.concatenate([self._pending_t, t])
        self._pending_w = np.vstack([self._pending_w, outputs])

    def _pair(self) -> Chunk | None:
        t, w = self._pending_t, self._pending_w
        # Before the first reading arrives nothing is known yet; after, earlier samples never pair.
        too_early = t < self._track.first_s if np.isfinite(self._track.first_s) else np.zeros(len(t), bool)
        too_late = t > self.end_s + END_SLACK_S
        ready = ~too_early & ~too_late & (t <= self._track.last_s)
        self.unpaired += int(np.count_nonzero(too_early | too_late))
        waiting = ~(ready | too_early | too_late)
        self._pending_t, self._pending_w = t[waiting], w[waiting]
        if not ready.any():
            return None
        t_ready, w_ready = t[ready], w[ready]
        temp, gyro = w_ready[:, self.columns], w_ready[:, self.columns + 1:]
        chunk = Chunk(t_ready, self._track.at(t_ready), w_ready[:, :self.columns], self.unit, self._lost_angles,
                      self._lost_outputs, on_every_sample(temp), on_every_sample(gyro))
        self._lost_angles = self._lost_outputs = 0
        oldest = self._pending_t[0] if len(self._pending_t) else t_ready[-1]
        self._track.forget_before(oldest)
        self.samples += len(chunk)
        self.last_t_s = float(t_ready[-1])
        return chunk

    def _publish(self, chunk: Chunk | None) -> list[Chunk]:
        if chunk is None:
            return []
        for callback in self._subscribers:
            callback(chunk)
        return [chunk]
