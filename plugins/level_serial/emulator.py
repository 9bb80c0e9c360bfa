"""An emulated inclinometer: answers the protocol's queries with a tilt from the simulator's truth."""
from __future__ import annotations

import numpy as np

from triadcal.plugins.api import ProtocolError

from . import protocol as p


class InclinometerEmulator:
    """Reads `x_deg`, `y_deg` plus white noise of `noise_deg` (drawn from the injected rng)."""

    def __init__(self, x_deg: float, y_deg: float, noise_deg: float, rng: np.random.Generator,
                 identity=("EMU-INCL", "0001", "1.0")):
        self.x_deg, self.y_deg, self.noise_deg, self.rng = x_deg, y_deg, noise_deg, rng
        self.identity = identity
        self.settled = True

    def reply(self, line: bytes) -> bytes:
        try:
            command = p.parse_command(line)
        except ProtocolError:
            return p.encode_error("?", "E03", "bad line")
        if command == "ID":
            return p.encode_identity(*self.identity)
        if command == "RD":
            if not self.settled:
                return p.encode_error("RD", "E30", "not settled")
            dx, dy = self.rng.normal(0.0, self.noise_deg, 2)
            return p.encode_tilt(p.Tilt(self.x_deg + dx, self.y_deg + dy, 23.5))
        return p.encode_error(command, "E01", "unknown command")
