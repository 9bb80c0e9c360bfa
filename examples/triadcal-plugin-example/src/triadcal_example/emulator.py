"""The example module's firmware, emulated: the triad on an EmulatedRig's platter (the
simulator's VirtualRig, so the outputs follow the stand and the truth is known), speaking
protocol.py on a byte link: a PtyLink or TcpLink served by an EmulatorHost thread, or
the conformance kit's InstantLink, where the driver's reads poll it.

Outputs are the rig's mV in counts of lsb_uV; the module's clock counts from its first
poll (its power-on), not from the host's. Fault knob, safe from any thread:
`disconnect()` drops the link at the next poll.
"""
from __future__ import annotations

import numpy as np

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.emulation.rig import EmulatedRig, due_samples

from . import protocol as p


class LineModuleEmulator:
    def __init__(self, rig: EmulatedRig, link, *, rate_hz: float | None = None, lsb_uV: float = 50.0,
                 model: str = "EXAMPLE-3X"):
        self.rig, self.link = rig, link
        self.rate_hz = float(rate_hz or rig.config.sample_rate_hz)
        self.lsb_uV, self.model = lsb_uV, model
        self.commands: list[str] = []
        self._drop = False
        self._session = None
        self._pending = b""
        self._power_on: float | None = None
        self._streaming = False
        self._t0 = 0.0
        self._next = 0

    def disconnect(self) -> None:
        self._drop = True

    def poll(self, now: float) -> None:
        if self._power_on is None:
            self._power_on = now
        if self._drop:
            self._drop = False
            self.link.drop()
        data = self.link.read()
        if self.link.session != self._session:  # a new client: a fresh start
            self._session, self._pending, self._streaming = self.link.session, b"", False
        try:
            lines, self._pending = p.split_lines(self._pending, data)
        except ProtocolError:
            lines, self._pending = [], b""
            self.link.write(p.encode_err("?", "line too long"))
        for line in lines:
            self.link.write(self._handle(line.decode("ascii", "replace").strip(), now))
        if self._streaming:
            self._write_samples(now)

    def close(self) -> None:
        self.link.close()

    def _handle(self, command: str, now: float) -> bytes:
        self.commands.append(command)
        if command == "INFO":
            return p.encode_info(self.rate_hz, self.model)
        if command == "START":
            self._streaming, self._t0, self._next = True, now, 0
        elif command == "STOP":
            self._streaming = False
        else:
            return p.encode_err(command or "?", "unknown command")
        return p.encode_ok(command)

    def _write_samples(self, now: float) -> None:
        k, t = due_samples(self._next, self._t0, self.rate_hz, now)
        if not len(k):
            return
        counts = np.round(self.rig.virtual.outputs(t) * (1e3 / self.lsb_uV)).astype(np.int64)
        self.link.write(b"".join(p.encode_sample(int(kk), float(tt) - self._power_on, c)
                                 for kk, tt, c in zip(k, t, counts)))
        self._next = int(k[-1]) + 1
