"""An in-process byte link on a ManualClock: an emulator and its driver, instantly.

The emulator's end is what PtyLink and TcpLink offer (read(), write(), drop(), connected,
session); the driver's end is a pyserial-like port from `open_port`, the hook the
drivers take for their transport. Whenever the driver reads and nothing is waiting, the
clock advances by chunk_s and the emulator is polled at the new now: the data, not the
wall clock, set the pace, and no test waits.

For drivers that read in the caller's thread. A driver with a reader thread of its own
would advance the clock as fast as that thread spins: serve its emulator on a PtyLink or
TcpLink with plugins.emulation.rig.EmulatorHost instead.
"""
from __future__ import annotations

import serial

from triadcal.plugins.api import ManualClock


class InstantLink:
    url = "instant://"

    def __init__(self, clock: ManualClock, chunk_s: float = 0.05):
        if not chunk_s > 0:
            raise ValueError(f"chunk_s must be positive, got {chunk_s}")
        self.clock, self.chunk_s = clock, float(chunk_s)
        self.session = 1
        self.connected = True
        self._to_emulator = bytearray()
        self._to_driver = bytearray()
        self._poll = None

    def serve(self, emulator) -> None:
        """The emulator whose poll(now) the driver's reads run."""
        self._poll = emulator.poll

    # --- the emulator's end ---

    def read(self) -> bytes:
        data = bytes(self._to_emulator)
        self._to_emulator.clear()
        return data

    def write(self, data: bytes) -> None:
        if self.connected:
            self._to_driver += data

    def drop(self) -> None:
        self.connected = False

    def close(self) -> None:
        self.drop()

    # --- the driver's end ---

    def open_port(self, url: str, baudrate: int, device: str) -> InstantPort:
        if self._poll is None:
            raise RuntimeError("InstantLink: serve(emulator) before the driver opens the port")
        return InstantPort(self)

    @property
    def waiting_for_driver(self) -> int:
        return len(self._to_driver)

    def read_for_driver(self, size: int) -> bytes:
        if not self._to_driver and self.connected:
            self.clock.advance(self.chunk_s)
            self._poll(self.clock.now())
        if not self._to_driver and not self.connected:
            raise serial.SerialException("the instant link was dropped")
        data = bytes(self._to_driver[:size])
        del self._to_driver[:size]
        return data

    def write_from_driver(self, data: bytes) -> int:
        if not self.connected:
            raise serial.SerialException("the instant link was dropped")
        self._to_emulator += data
        return len(data)


class InstantPort:
    """The driver's end: read() and write() as a pyserial port's, without the waiting."""

    def __init__(self, link: InstantLink):
        self._link = link
        self.is_open = True

    @property
    def in_waiting(self) -> int:
        return self._link.waiting_for_driver

    def read(self, size: int = 1) -> bytes:
        return self._link.read_for_driver(size)

    def write(self, data: bytes) -> int:
        return self._link.write_from_driver(data)

    def close(self) -> None:
        self.is_open = False
