"""An emulated stream board: the triad on the shared EmulatedRig's platter, printing csv lines or
sending binary frames as its StreamFormat describes, from power-on, whatever the host says.
Raw values are the rig's outputs over the board's scale, rounded for integer fields. A layout
that names `temp` carries the module's temperature (its sensor's readings where the rig's module
reports one, else the steady truth); one that names gx, gy, gz carries the platter's true rate
(a gyro without errors) over `gyro_scale_dps`.

Fault knobs, safe from any thread: `mute` (the board stopped streaming), `garbage_next(n)`
(the next n lines or frames go out corrupted), `disconnect()` (drops the link at the next poll).
"""
from __future__ import annotations

import numpy as np

from triadcal.estimator.gyro.simulate import true_rate_dps
from triadcal.plugins.emulation.rig import EmulatedRig, due_samples

from . import protocol as p


class StreamBoardEmulator:
    def __init__(self, rig: EmulatedRig, link, fmt: p.StreamFormat, *, rate_hz: float, scale: float = 1.0,
                 gyro_scale_dps: float = 1.0, seq_modulus: int = 65536):
        self.rig, self.link, self.format = rig, link, fmt
        self.rate_hz, self.scale, self.seq_modulus = float(rate_hz), float(scale), seq_modulus
        self.gyro_scale_dps = float(gyro_scale_dps)
        self.received = b""  # what the host sent (start and stop commands)
        self.mute = False
        self._garbage = 0
        self._drop = False
        self._next = 0
        self.power_on_s: float | None = None  # power-on: the first poll

    def garbage_next(self, n: int = 1) -> None:
        self._garbage += n

    def disconnect(self) -> None:
        self._drop = True

    def poll(self, now: float) -> None:
        if self._drop:
            self._drop = False
            self.link.drop()
        self.received += self.link.read()
        if self.power_on_s is None:
            self.power_on_s = now
        k, t = due_samples(self._next, self.power_on_s, self.rate_hz, now)
        if not len(k):
            return
        self._next = int(k[-1]) + 1
        if not self.mute:
            self.link.write(self.encode(k, t))

    def close(self) -> None:
        self.link.close()

    def encode(self, k: np.ndarray, t: np.ndarray) -> bytes:
        """The samples k at times t (since power-on) as the board sends them."""
        virtual, config, fields = self.rig.virtual, self.rig.config, self.format.fields
        raw = virtual.outputs(t) / self.scale  # encode_frame rounds it for integer fields
        temps: list = [None] * len(t)
        if "temp" in fields:
            temps = list(virtual.temperature_readings(t) if config.reports_temperature
                         else config.true_temperature_C(t))
        gyros: list = [None] * len(t)
        if "gx" in fields:
            gyros = [tuple(map(float, g)) for g in true_rate_dps(virtual.config, t, None) / self.gyro_scale_dps]
        assert self.power_on_s is not None
        chunks = []
        for kk, tt, values, temp, gyro in zip(k, t, raw, temps, gyros):
            sample = p.Sample(float(tt - self.power_on_s), int(kk) % self.seq_modulus, tuple(float(v) for v in values),
                              None if temp is None else float(temp), gyro)
            encoded = (p.encode_frame if self.format.kind == "binary" else p.encode_line)(self.format, sample)
            if self._garbage:
                self._garbage -= 1
                encoded = _corrupted(encoded, self.format.kind == "binary")
            chunks.append(encoded)
        return b"".join(chunks)


def _corrupted(encoded: bytes, binary: bool) -> bytes:
    """A frame with a wrong checksum (its last byte), or a line of letters (digits, signs and
    delimiters XOR 0x5A) with its line end kept."""
    if binary:
        return encoded[:-1] + bytes((encoded[-1] ^ 0xFF,))
    return bytes(b ^ 0x5A for b in encoded[:-1]) + encoded[-1:]
