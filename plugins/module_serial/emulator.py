"""An emulated accelerometer module: the triad on the shared EmulatedRig's platter, streaming
protocol.py frames on a byte link. Outputs are the VirtualRig's (mV) in counts of lsb_nV.

Fault knobs, safe from any thread: `mute` (a module that stopped answering),
`corrupt_next(n)` (the next n frames go out with a bad CRC), `disconnect()` (drops the
link at the next poll). The module samples and stamps on its own clock, and the link
delays its frames (`timing`: plugins.emulation.timing; the default is exact).
"""
from __future__ import annotations

import numpy as np

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.emulation.links import LinkReader
from triadcal.plugins.emulation.rig import EmulatedRig, due_samples
from triadcal.plugins.emulation.timing import IDEAL, DelayedDelivery, DeviceClock, LinkTiming

from . import protocol as p

MAX_RATE_HZ = 10_000.0


class ModuleSerialEmulator:
    def __init__(self, rig: EmulatedRig, link, *, rate_hz: float | None = None, lsb_nV: int = 1000,
                 model: str = "EMU-ADXL325x3", timing: LinkTiming = IDEAL, rng: np.random.Generator | None = None):
        self.rig, self.link = rig, link
        self.clock = DeviceClock(timing)
        self._delivery = DelayedDelivery(timing, rng if rng is not None else np.random.default_rng(0))
        self._reader = LinkReader(link)
        self.rate_hz = float(rate_hz or rig.config.sample_rate_hz)
        self.lsb_nV, self.model = lsb_nV, model
        self.commands: list[str] = []
        self.mute = False
        self._corrupt = 0
        self._decoder = p.FrameDecoder()
        self._streaming = False
        self._t0 = 0.0
        self._seq = 0

    def corrupt_next(self, n: int = 1) -> None:
        self._corrupt += n

    def disconnect(self) -> None:
        self._reader.disconnect()

    def poll(self, now: float) -> None:
        data, fresh = self._reader.read()
        if fresh:
            self._decoder, self._streaming = p.FrameDecoder(), False
            self._delivery.clear()
        for frame in self._decoder.feed(data):
            reply = self._handle(frame, now)
            if not self.mute:
                self.link.write(reply)
        if self._streaming and not self.mute:
            self._write_samples(now)
        if arrived := self._delivery.arrived(now):
            self.link.write(b"".join(arrived))

    def close(self) -> None:
        self.link.close()

    def _handle(self, frame: p.Frame, now: float) -> bytes:
        self.commands.append(p.COMMANDS.get(frame.type, f"0x{frame.type:02X}"))
        if frame.type == p.INFO_REQUEST:
            return p.encode_info(self.rate_hz, self.lsb_nV, self.model)
        if frame.type == p.START:
            self._streaming, self._t0, self._seq = True, float(self.clock.device_time(now)), 0
        elif frame.type == p.STOP:
            self._streaming = False
        elif frame.type == p.SET_RATE:
            try:
                rate = p.parse_set_rate(frame.payload)
            except ProtocolError:
                return p.encode_ack(frame.type, 2)
            if rate > MAX_RATE_HZ:
                return p.encode_ack(frame.type, 3)
            self.rate_hz = rate
        else:
            return p.encode_ack(frame.type, 1)
        return p.encode_ack(frame.type)

    def _write_samples(self, now: float) -> None:
        # The module samples on its own clock: its sample k is due at its clock's t0 + k / rate.
        until = float(self.clock.device_time(self.rig.timeline.final_until(now)))
        k, t_device = due_samples(self._seq, self._t0, self.rate_hz, until)
        if not len(k):
            return
        t = self.clock.true_time(t_device)
        counts = np.round(self.rig.virtual.outputs(t) * (1e6 / self.lsb_nV)).astype(np.int64)
        frames = [p.encode_sample(int(kk), float(td), c) for kk, td, c in zip(k, t_device, counts)]
        self._seq = int(k[-1]) + 1
        for i in range(min(self._corrupt, len(frames))):
            frames[i] = frames[i][:-1] + bytes([frames[i][-1] ^ 0xFF])
        self._corrupt -= min(self._corrupt, len(frames))
        self._delivery.send(t, frames)
