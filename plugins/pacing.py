"""How simulated and replayed devices keep time: real pace, or instant on a ManualClock.

Real pace: the context clock is the host's and a read returns what is due by now.
Instant: the context clock is a ManualClock and every read of the module (or of the
stand when no module is attached) advances it by `chunk_s` first, so the data, not
the wall clock, sets the pace and a 100 s run takes well under a second.
"""
from __future__ import annotations

from triadcal.plugins.api import DeviceContext, ManualClock


class Pacer:
    def __init__(self, context: DeviceContext, chunk_s: float, what: str):
        if context.instant and not isinstance(context.clock, ManualClock):
            raise ValueError(f"the {what} run instantly only on a ManualClock: "
                             "pass DeviceContext(clock=ManualClock(), instant=True)")
        if not chunk_s > 0:
            raise ValueError(f"chunk_s must be positive, got {chunk_s}")
        self.context = context
        self.chunk_s = float(chunk_s)
        self.module_attached = False

    def now(self, reader: str) -> float:
        """The current time for a read by `reader` ("stand" or "module")."""
        if self.context.instant and (reader == "module" or not self.module_attached):
            self.context.clock.advance(self.chunk_s)
        return self.context.clock.now()
