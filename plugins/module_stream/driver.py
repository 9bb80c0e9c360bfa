"""The configurable stream module: any board that prints sample lines or sends fixed frames,
as an AccelerometerModule. pyserial's threaded reader (serial.threaded) reads the port:
a Packetizer splits text into lines, a Protocol feeds binary chunks to the FrameDecoder.

Such a board streams from power-on and takes no commands (optionally a start and a stop
text); the driver keeps what arrives between start() and stop(). Its time is the board's
`t` field, else the sample counter's (`seq`), else the count of samples since open(),
over the nominal rate; one DeviceTimeSync puts it on the session's time base. A board's
`temp` (deg C) and gyro (`gx..gz` times `gyro_scale_dps`) ride along as the blocks' temp_C
and gyro_dps, on a block only when every sample in it has them. Garbage
(lines or frames that do not decode) is counted; more than `max_garbage` of them end the
stream with a ProtocolError that says how many.
"""
from __future__ import annotations

import logging
import math
import threading

import serial
import serial.threaded

from triadcal.plugins.api import (
    AccelerometerModule,
    DeviceDisconnected,
    DeviceInfo,
    MonotonicClock,
    OutputBlock,
    ProtocolError,
    on_every_sample,
)
from triadcal.plugins.wire import (
    READ_TIMEOUT_S,
    DeviceTimeSync,
    SequenceCounter,
    StreamBuffer,
    link_error,
    open_serial_url,
    write_port,
)

from . import protocol as p

PLUGIN = "module_stream"  # the entry-point name, as DeviceInfo.plugin
log = logging.getLogger(__name__)


class _Lines(serial.threaded.Packetizer):
    TERMINATOR = b"\n"

    def __init__(self, module: StreamModule):
        super().__init__()
        self._module = module

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if len(self.buffer) > p.MAX_LINE:  # no line end in sight: noise, not a line
            self.buffer.clear()
            self._module.garbage_seen(ProtocolError(f"more than {p.MAX_LINE} bytes without a line end"))

    def handle_packet(self, packet: bytes) -> None:
        try:
            sample = p.parse_line(self._module.format, packet)
        except ProtocolError as exc:
            self._module.garbage_seen(exc)
            return
        self._module.sample_received(sample)

    def connection_lost(self, exc: BaseException | None) -> None:
        self._module.link_ended(exc)


class _Frames(serial.threaded.Protocol):
    def __init__(self, module: StreamModule):
        self._module = module
        self._decoder = p.FrameDecoder(module.format)

    def data_received(self, data: bytes) -> None:
        before = self._decoder.garbage
        samples = self._decoder.feed(data)
        for _ in range(self._decoder.garbage - before):
            self._module.garbage_seen(ProtocolError("a frame with a bad checksum, or bytes between frames"))
        for sample in samples:
            self._module.sample_received(sample)

    def connection_lost(self, exc: BaseException | None) -> None:
        self._module.link_ended(exc)


class _ChunkedReads:
    """The port as ReaderThread sees it. Its loop reads `in_waiting or 1` bytes, and a socket://
    port's in_waiting is 0 or 1 (a select): a fast stream would be read byte by byte and fall
    behind. Here each read takes what arrives within the port's timeout, up to in_waiting bytes."""

    in_waiting = 4096

    def __init__(self, port):
        object.__setattr__(self, "_port", port)

    def __getattr__(self, name: str):
        return getattr(self._port, name)

    def __setattr__(self, name: str, value) -> None:
        setattr(self._port, name, value)


class StreamModule(AccelerometerModule):
    def __init__(self, url: str, fmt: p.StreamFormat, *, sample_rate_hz: float, unit: str = "counts",
                 scale: float = 1.0, gyro_scale_dps: float = 1.0, baudrate: int = 115200,
                 seq_modulus: int = 65536, start_command: bytes = b"",
                 stop_command: bytes = b"", timeout_s: float = 1.0, max_garbage: int = 10,
                 time_sync: DeviceTimeSync | None = None, open_port=open_serial_url, name: str = "stream"):
        self.url, self.format, self.baudrate = url, fmt, baudrate
        self.sample_rate_hz, self.unit, self.scale = float(sample_rate_hz), unit, float(scale)
        self.gyro_scale_dps = float(gyro_scale_dps)
        self.start_command, self.stop_command = start_command, stop_command
        self.timeout_s, self.max_garbage, self.name = timeout_s, max_garbage, name
        self.info = DeviceInfo("module", PLUGIN, model=f"{fmt.kind} stream")
        self.garbage_frames = 0
        self._time = time_sync or DeviceTimeSync(MonotonicClock())
        self._seq = SequenceCounter(seq_modulus)
        self._received = 0  # samples since open(), kept or not: the board's time when it sends none
        self._accepting = False
        self._lock = threading.Lock()
        self._samples = StreamBuffer(7, name)  # the raw outputs, the temperature and the raw gyro (NaN: none)
        self._open_port = open_port
        self._port = None
        self._reader: serial.threaded.ReaderThread | None = None

    def open(self) -> None:
        self._port = self._open_port(self.url, self.baudrate, self.name)
        protocol = _Frames if self.format.kind == "binary" else _Lines
        self._reader = serial.threaded.ReaderThread(_ChunkedReads(self._port), lambda: protocol(self))
        self._reader.start()
        self._reader.connect()  # waits for the protocol; the reader has set its own port timeout by then
        self._port.timeout = READ_TIMEOUT_S  # socket:// has no cancel_read: keep stop() from waiting a second

    def close(self) -> None:
        if self._reader is None:
            return
        self._samples.end_before_close(self.stop, "the stream")
        self._reader.close()
        self._reader = self._port = None

    def start(self) -> None:
        with self._lock:
            self._accepting = True
        self._samples.expect(True)
        self._send(self.start_command)

    def stop(self) -> None:
        with self._lock:
            self._accepting = False
        self._samples.expect(False)
        self._send(self.stop_command)

    def read_outputs(self) -> OutputBlock:
        taken = self._samples.take(self.timeout_s)
        temp, gyro = taken.rows[:, 3], taken.rows[:, 4:7] * self.gyro_scale_dps
        return OutputBlock(taken.t, taken.rows[:, :3] * self.scale, self.unit, taken.lost, taken.t_device,
                           taken.t_received, on_every_sample(temp), on_every_sample(gyro))

    def _send(self, command: bytes) -> None:
        if self._port is None:
            raise DeviceDisconnected(f"{self.name}: not open")
        if command:
            write_port(self._port, command, self.name)

    # --- called by the reader thread ---

    def sample_received(self, sample: p.Sample) -> None:
        with self._lock:
            self._received += 1
            lost = self._seq.feed(sample.seq) if sample.seq is not None else 0
            if lost is None or not self._accepting:  # a repeated counter, or the stream is not wanted now
                self._samples.touch()
                return
            if sample.t_s is not None:
                t_device = sample.t_s
            else:
                index = self._seq.index if sample.seq is not None else self._received - 1
                t_device = index / self.sample_rate_hz
            # Under the lock: once stop() has returned, no sample taken before it can still land.
            temp = math.nan if sample.temp_C is None else sample.temp_C
            gyro = sample.gyro or (math.nan,) * 3
            self._samples.append_stamped(self._time, t_device, (*sample.raw, temp, *gyro), lost)

    def garbage_seen(self, error: ProtocolError) -> None:
        self.garbage_frames += 1
        self._samples.touch()
        if self.garbage_frames > self.max_garbage:
            self._samples.fail(ProtocolError(f"{self.name}: {self.garbage_frames} garbage frames or lines "
                                             f"({self.max_garbage} tolerated); the last: {error}"))
        else:
            log.info("%s: garbage %d of %d tolerated: %s", self.name, self.garbage_frames, self.max_garbage, error)

    def link_ended(self, exc: BaseException | None) -> None:
        if exc is not None:  # None: close() ended the reader
            self._samples.fail(link_error(self.name, self.url, exc if isinstance(exc, Exception)
                                          else serial.SerialException(str(exc))))
