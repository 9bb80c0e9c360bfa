"""LineModule: the AccelerometerModule API over the example's line protocol (protocol.py),
on any pyserial URL.

It reads in the caller's thread: each read_outputs() takes what arrives within the
port's read timeout (20 ms), so the stream needs no thread of its own and runs
instantly on the conformance kit's InstantLink. The wire
helpers of triadcal.plugins.wire do the rest, as for the built-in drivers: the port,
sequence gaps, the device clock on the session's time base, and a stream buffer that
raises its error only once every sample before it has been taken.
"""
from __future__ import annotations

import threading
import time

import serial

from triadcal.plugins.api import (
    AccelerometerModule,
    DeviceDisconnected,
    DeviceError,
    DeviceInfo,
    DeviceTimeout,
    MonotonicClock,
    OutputBlock,
    ProtocolError,
)
from triadcal.plugins.wire import DeviceTimeSync, SequenceCounter, StreamBuffer, link_error, open_serial_url, write_port

from . import protocol as p

PLUGIN = "example"  # the entry-point name, as DeviceInfo.plugin
READ_SIZE = 4096


class LineModule(AccelerometerModule):
    """Reads the module's rate and model at open; start() starts its sample lines.

    A line that does not parse ends the stream with a ProtocolError naming it; a lost link
    ends it with DeviceDisconnected, a module silent for timeout_s with DeviceTimeout.
    """

    unit = "counts"

    def __init__(self, url: str, *, baudrate: int = 115200, timeout_s: float = 1.0,
                 time_sync: DeviceTimeSync | None = None, open_port=open_serial_url, name: str = "example-lines"):
        self.url, self.baudrate, self.timeout_s, self.name = url, baudrate, timeout_s, name
        self.info = DeviceInfo("module", PLUGIN)
        self.sample_rate_hz = float("nan")  # read from the module by open()
        self._open_port = open_port  # (url, baudrate, device name) -> a pyserial port
        self._port = None
        self._time = time_sync or DeviceTimeSync(MonotonicClock())
        self._pending = b""
        self._replies: list[p.Reply] = []
        self._seq = SequenceCounter(p.SEQ_MODULUS)
        self._samples = StreamBuffer(3, name)
        self._lock = threading.RLock()  # one caller at a time on the port

    def open(self) -> None:
        with self._lock:
            self._port = self._open_port(self.url, self.baudrate, self.name)
            try:
                info = self._parse(p.parse_info, self._command("INFO"))
            except DeviceError:
                self.close()
                raise
            self.info = DeviceInfo("module", PLUGIN, info.model)
            self.sample_rate_hz = info.rate_hz

    def close(self) -> None:
        with self._lock:
            if self._port is None:
                return
            self._samples.end_before_close(self.stop, "the stream")
            self._port.close()
            self._port = None

    def start(self) -> None:
        with self._lock:
            self._seq.reset()
            self._command("START")
            self._samples.expect(True)

    def stop(self) -> None:
        """Stops the stream, also after a corrupt line; raises the DeviceError that kept the
        STOP from being confirmed."""
        with self._lock:
            self._samples.expect(False)
            self._command("STOP")

    def read_outputs(self) -> OutputBlock:
        with self._lock:
            self._receive()
            taken = self._samples.take(self.timeout_s)
        return OutputBlock(taken.t, taken.rows, self.unit, taken.lost, taken.t_device, taken.t_received)

    # --- the link ---

    def _command(self, name: str) -> str:
        """Sends a command and returns its reply's text; samples arriving meanwhile are kept."""
        if self._port is None:
            raise DeviceDisconnected(f"{self.name}: not open")
        self._refuse_if_gone()
        write_port(self._port, p.encode_command(name), self.name)
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            self._receive()
            self._refuse_if_gone()
            for reply in self._replies:
                if reply.command == name:
                    self._replies.remove(reply)
                    if not reply.ok:
                        raise DeviceError(f"{self.name}: {name} refused: {reply.text}")
                    return reply.text
        raise DeviceTimeout(f"{self.name} {name}: no reply within {self.timeout_s:g} s (the device stopped answering)")

    def _parse(self, parse, *data):
        """What a protocol.py parser makes of data; its ProtocolError with this device's name."""
        try:
            return parse(*data)
        except ProtocolError as exc:
            raise ProtocolError(f"{self.name}: {exc}") from None

    def _refuse_if_gone(self) -> None:
        if isinstance(self._samples.error, DeviceDisconnected):
            raise self._samples.error

    def _receive(self) -> None:
        """Takes what the port holds: samples into the stream, replies for _command."""
        if self._port is None or isinstance(self._samples.error, DeviceDisconnected):
            return
        try:
            data = self._port.read(READ_SIZE)
        except (serial.SerialException, OSError) as exc:
            self._samples.fail(link_error(self.name, self.url, exc))
            return
        if not data:
            return
        self._samples.touch()
        try:
            lines, self._pending = self._parse(p.split_lines, self._pending, data)
        except ProtocolError as exc:
            lines, self._pending = [], b""
            self._samples.fail(exc)
        for line in lines:
            try:
                message = self._parse(p.parse_line, line)
            except ProtocolError as exc:
                self._samples.fail(exc)
                continue
            if isinstance(message, p.Sample):
                lost = self._seq.feed(message.seq)
                if lost is not None:
                    self._samples.append_stamped(self._time, message.t_s, message.counts, lost)
            else:
                self._replies.append(message)
