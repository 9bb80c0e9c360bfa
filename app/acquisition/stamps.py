"""The stamp checks of one device stream: time that jumps ahead, goes backwards or repeats
(docs/recording.md, "Broken streams"). One `StampChecker` a stream serves both the live
acquisition (AcquisitionStream, stamps on the host's time base) and the export (the
recording's raw device stamps, before the clock maps are fitted to them).

A reading's counter is its place in the device's sequence: its row plus the readings lost
before it (the blocks' `lost`). A healthy stream advances by the counter times its step,
so every step between two readings either fits (within TOLERANCE of a step) or breaks.
The readings between breaks form segments:

- a segment of MIN_RUN readings or more is the stream on a line; it is kept. If it does
  not continue the previous line, the stream stepped: back (a reversal, or a clock reset)
  it is moved to continue by the counter; ahead it is a gap, unless the receive times
  (when the device has a clock of its own) advanced much less, and then it is moved back by
  the counter, or by the receive times where they say more time passed;
- a shorter segment is a glitch (one forged stamp, a burst of duplicates); its readings are
  placed by the counter between the lines around it where the counter spans them exactly,
  before the first line by the counter and its step, and dropped where neither holds.

Readings are held while a glitch waits for the line after it (at most MIN_RUN readings
past the last one); `finish()` decides the rest, taking a trailing segment as a line.
What comes out is strictly increasing.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

MIN_RUN = 32  # readings on one line that make it the stream's, not a glitch
MIN_STEPS = 8  # fitting steps needed to know the stream's step
TOLERANCE = 0.75  # of a step: a half-pace slew (plugins.wire.DeviceTimeSync) still fits, a repeat does not
RATE_TOLERANCE = 1e-3  # per counted step: a device clock's rate error and the step's estimate
RECEIVE_SLACK_S = 0.5  # how far receive times may disagree with stamps before they are believed
MAX_HELD = 4 * MIN_RUN  # held this long without a line, the stream is irregular: decided as it stands
REASONS = ("jump", "reversal", "duplicate", "invalid")


@dataclass
class StampCounts:
    """Readings whose stamps were repaired, and dropped, by reason (REASONS)."""

    repaired: dict[str, int] = field(default_factory=dict)
    dropped: dict[str, int] = field(default_factory=dict)

    def add(self, other: StampCounts) -> None:
        for mine, theirs in ((self.repaired, other.repaired), (self.dropped, other.dropped)):
            _count(mine, theirs)

    def describe(self, stream: str) -> str | None:
        """One line for stderr, or None when nothing was wrong."""
        parts = [f"{sum(counts.values())} readings {verb} ({', '.join(f'{n} {r}' for r, n in sorted(counts.items()))})"
                 for verb, counts in (("repaired by the counter", self.repaired),
                                      ("dropped", self.dropped)) if counts]
        return f"{stream}: time stamps that jump, go back or repeat: {'; '.join(parts)}" if parts else None


class StampChecker:
    """One stream's checks; `width`: the columns of the rows that travel with the stamps."""

    def __init__(self, width: int) -> None:
        self.step = np.nan  # the stream's step per counted reading, once known
        self.counts = StampCounts()
        self._next_k = 0
        self._anchor: tuple[float, float, float] | None = None  # the last reading out: (counter, stamp, receive)
        self._k: np.ndarray = np.empty(0)
        self._t: np.ndarray = np.empty(0)
        self._r: np.ndarray = np.empty(0)
        self._rows = np.empty((0, width))
        self._receive: bool | None = None
        self._stamp_before = np.nan  # the stamp, as it came, of the reading before the held ones
        self._last_fed = np.nan  # the stamp of the last reading fed
        self._unplaced = 0  # readings counted missing that the stamps have not yet placed

    def feed(self, t, rows, lost=0, received=None) -> tuple[np.ndarray, np.ndarray]:
        """Readings stamped t with their rows; `lost`: the block's readings that never arrived, as the
        device API counts them (or a count a reading: a recorded block's, on its first row); received:
        their host receive times, None for a device on the host's time base. Returns the (stamps,
        rows) decided so far, in order."""
        t, rows = np.asarray(t, float), np.asarray(rows, float)
        missed = np.zeros(len(t))
        if np.ndim(lost):  # a count a reading: a recorded block's, on its first row
            cuts = np.r_[0, np.flatnonzero(np.asarray(lost))]
            for start, stop in zip(cuts, np.r_[cuts[1:], len(t)]):
                if stop > start:
                    missed[start:stop] = self._where_missing(t[start:stop], int(np.asarray(lost)[start]))
                    self._last_fed = float(t[stop - 1])
        elif len(t):
            missed[:] = self._where_missing(t, int(lost))
        k = self._next_k + np.arange(len(t)) + np.cumsum(missed)
        if len(t):
            self._next_k = int(k[-1]) + 1
            self._last_fed = float(t[-1])
        else:
            self._next_k += int(np.sum(lost))
        self._receive = received is not None if self._receive is None else self._receive
        r = t if received is None else np.asarray(received, float)
        overdue = len(self._t) >= MAX_HELD
        self._k, self._t, self._r = (np.concatenate([a, b]) for a, b in ((self._k, k), (self._t, t), (self._r, r)))
        self._rows = np.concatenate([self._rows, rows.reshape(len(t), self._rows.shape[1])])
        return self._decide(final=overdue)

    def _where_missing(self, t: np.ndarray, lost: int) -> np.ndarray:
        """A block's count of missing readings spread over it: the device API counts the readings of a
        block that never arrived, wherever they were. They go into the gaps of its stamps, as many as
        each gap holds steps; the rest were missed before its first reading or after its last, which
        the gap before the next block's first reading tells (so they wait for it). Stamps whose gaps
        hold more than the count (the stamps themselves are wrong) get the whole count before the
        first reading."""
        missed = np.zeros(len(t))
        step = self.step
        if not np.isfinite(step):
            diffs = np.diff(np.r_[self._last_fed, t])
            diffs = diffs[np.isfinite(diffs) & (diffs > 0)]
            step = float(np.min(diffs)) if len(diffs) else np.nan
        with np.errstate(invalid="ignore"):
            gaps = np.rint(np.diff(t) / step) - 1
            before = np.rint((t[0] - self._last_fed) / step) - 1
        if len(t) > 1 and np.isfinite(gaps).all() and (gaps >= 0).all() and gaps.sum() <= lost:
            missed[1:] = gaps
        unplaced = self._unplaced + lost - int(missed[1:].sum())
        missed[0] = min(unplaced, max(int(before), 0)) if np.isfinite(before) else unplaced
        self._unplaced = unplaced - int(missed[0])
        return missed

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """No more readings: the held ones decided."""
        return self._decide(final=True)

    # -- the decision ------------------------------------------------------------------

    def _decide(self, final: bool) -> tuple[np.ndarray, np.ndarray]:
        k, t, rows = self._k, self._t, self._rows
        if not len(t):
            return t, rows
        if np.isnan(self.step):
            steps = np.diff(t) / np.diff(k)
            steps = steps[np.isfinite(steps) & (steps > 0)]
            if len(steps) < MIN_STEPS and not final:
                return self._out(0, t, np.zeros(0, bool))
            self.step = float(np.median(steps)) if len(steps) else 1.0
        fits = self._fits(k[:-1], t[:-1], k[1:], t[1:])
        starts = np.flatnonzero(np.r_[True, ~fits])
        ends = np.r_[starts[1:], len(t)]
        finite = np.add.reduceat((~np.isfinite(t)).astype(int), starts) == 0
        long = (ends - starts >= MIN_RUN) & finite
        # Readings that continue the last line out are on it; at the start, readings without a break yet.
        if self._anchor is None:
            long[0] |= bool(finite[0] and len(starts) == 1)
        else:
            long[0] |= bool(finite[0] and self._fits(self._anchor[0], self._anchor[1], k[0], t[0]))
        if final:  # the segments after the last line are lines too: nothing follows to place them by
            last_long = int(np.flatnonzero(long)[-1]) if long.any() else -1
            long[last_long + 1:] = finite[last_long + 1:]
        out_t, keep = t.copy(), np.zeros(len(t), bool)
        glitches: list[int] = []  # indices of readings waiting for the next line
        done = 0  # readings decided
        for a, b, is_long in zip(starts, ends, long):
            if not is_long:
                glitches.extend(range(a, b))
                continue
            self._line(int(a), int(b), glitches, out_t, keep)
            glitches, done = [], b
        if final:
            self._drop(glitches, self._anchor)
            done = len(t)
        return self._out(done, out_t, keep)

    def _fits(self, k0, t0, k1, t1) -> np.ndarray:
        counted = (k1 - k0) * self.step
        with np.errstate(invalid="ignore"):
            return np.abs(t1 - t0 - counted) <= TOLERANCE * self.step + RATE_TOLERANCE * counted

    def _line(self, a: int, b: int, glitches: list[int], out_t: np.ndarray, keep: np.ndarray) -> None:
        """Readings a..b are the stream on a line: kept, moved where the stream stepped, and
        the glitches before them placed or dropped."""
        k, t, r = self._k, self._t, self._r
        keep[a:b] = True
        if self._anchor is None:  # before the first line: placed by the counter and its step
            self._place(glitches, t[a] - (k[a] - k[glitches]) * self.step, out_t, keep)
        else:
            k_a, t_a, r_a = self._anchor
            if self._fits(k_a, t_a, k[a], t[a]):
                self._place(glitches, t_a + (k[glitches] - k_a) / (k[a] - k_a) * (t[a] - t_a), out_t, keep)
            else:
                counted, gap, arrived = (k[a] - k_a) * self.step, t[a] - t_a, r[a] - r_a
                # Ahead of the counter is a gap it did not see, unless the receive times say otherwise.
                jumped = gap > counted and self._receive and abs(gap - arrived) > RECEIVE_SLACK_S
                if gap <= 0 or jumped:
                    elapsed = arrived if self._receive and arrived > counted + RECEIVE_SLACK_S else counted
                    self._reason_count(self.counts.repaired, range(a, b), t_a + (k[a:b] - k_a) * self.step)
                    out_t[a:b] += t_a + elapsed - t[a]
                self._drop(glitches, self._anchor)
        self._anchor = (k[b - 1], out_t[b - 1], r[b - 1])

    def _place(self, indices: list[int], stamps, out_t: np.ndarray, keep: np.ndarray) -> None:
        if indices:
            self._reason_count(self.counts.repaired, indices, stamps)
            out_t[indices] = stamps
            keep[indices] = True

    def _drop(self, indices: list[int], anchor) -> None:
        if indices:
            expected = np.inf if anchor is None else anchor[1] + (self._k[indices] - anchor[0]) * self.step
            self._reason_count(self.counts.dropped, indices, expected)

    def _reason_count(self, counts: dict[str, int], indices, expected) -> None:
        """What was wrong with each reading: not a number, the stamp before it again, or ahead
        of or behind where the counter puts it."""
        indices = np.asarray(indices, dtype=int)
        t = self._t[indices]
        before = np.where(indices > 0, self._t[np.maximum(indices - 1, 0)], self._stamp_before)
        expected = np.broadcast_to(np.asarray(expected, float), t.shape)
        reason = np.where(~np.isfinite(t), "invalid",
                          np.where(t == before, "duplicate", np.where(t > expected, "jump", "reversal")))
        names, n = np.unique(reason, return_counts=True)
        _count(counts, dict(zip(names.tolist(), n.tolist())))

    def _out(self, done: int, out_t: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = (out_t[:done][keep[:done]], self._rows[:done][keep[:done]])
        if done:
            self._stamp_before = self._t[done - 1]
        self._k, self._t, self._r, self._rows = self._k[done:], self._t[done:], self._r[done:], self._rows[done:]
        return out


def _count(counts: dict[str, int], more: dict[str, int]) -> None:
    for reason, n in more.items():
        counts[reason] = counts.get(reason, 0) + n
