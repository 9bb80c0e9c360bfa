"""Machinery the wire-protocol drivers share: opening a pyserial URL, a reader thread
whose transport errors always reach the caller, a serial link that waits for each
command's reply, sequence-gap counting, and the buffer a stream of readings lands in
between two reads.

Time stamps: the drivers stamp each reading with the DEVICE's time (the stand's
telemetry time, the module's sample time), not the host's arrival time: at 75 deg/s a
1 ms timing error is 4.5 arcmin of angle, far more than a host's serial or USB
latency jitter allows. Each device keeps its own clock; its DeviceTimeSync maps that clock
onto the DeviceContext's time base through a line fitted to the earliest arrivals
(plugins.clock_map), refitted as the stream runs. Devices that stamp on one clock share
one DeviceTimeSync (device_time_sync), which keeps them aligned to that clock's precision
whatever the host's receive times are worth. Each reading keeps its raw device
stamp and host receive time besides, so that a recording can be refitted over the whole
run afterwards (app.recording.reader).

Watchdogs and reply timeouts are real waits on real byte streams: they use the host's
monotonic clock, whatever the context's clock (which may run at an emulator's pace).
"""
from __future__ import annotations

import logging
import queue
import threading
import time
from typing import NamedTuple

import numpy as np
import serial

from .api import DeviceDisconnected, DeviceError, DeviceTimeout
from .clock_map import WINDOW_S, ClockMap, line_through_envelope
from .settings import Setting

log = logging.getLogger(__name__)

READ_TIMEOUT_S = 0.002  # one blocking read (pyserial waits for the whole chunk or this): it bounds the
# reader thread's reaction time, and how late after its arrival a reading's receive time is taken


# The settings of a link, shared by the wire drivers' schemas.
def url_setting() -> Setting:
    return Setting("url", "", "serial port or pyserial URL (COM3, /dev/ttyUSB0, socket://HOST:PORT, rfc2217://...)",
                   "serial-port", label="Port or URL")


def baudrate_setting(default: int) -> Setting:
    return Setting("baudrate", default, "line speed of a serial port (ignored by socket:// links)",
                   unit="Bd", minimum=300, maximum=12_000_000, label="Baud rate")


def timeout_setting(doc: str = "how long the device may stay silent before it counts as lost") -> Setting:
    return Setting("timeout_s", 1.0, doc, unit="s", minimum=0.05, maximum=60.0)


def can_bus_settings() -> tuple[Setting, ...]:
    return (Setting("interface", "socketcan", "python-can interface (socketcan in a lab, virtual in tests)",
                    "can-interface", label="CAN interface"),
            Setting("channel", "can0", "the interface's channel (can0, PCAN_USBBUS1, a virtual channel name)",
                    "can-channel", label="CAN channel"),
            Setting("bitrate", 0, "bus bit rate; 0 keeps the interface's own", unit="bit/s", minimum=0,
                    maximum=8_000_000, label="Bit rate"))


def open_serial_url(url: str, baudrate: int, device: str):
    """A pyserial port for any URL (a device path, socket://, loop://, rfc2217://...)."""
    if not url:
        raise DeviceError(f"{device}: no port set (the setting 'url': a device path or a pyserial URL)")
    try:
        return serial.serial_for_url(url, baudrate=baudrate, timeout=READ_TIMEOUT_S, write_timeout=1.0)
    except (serial.SerialException, ValueError, OSError) as exc:
        raise DeviceDisconnected(f"{device}: cannot open {url}: {exc}") from None


def write_port(port, data: bytes, device: str) -> None:
    try:
        port.write(data)
    except (serial.SerialException, OSError) as exc:
        raise DeviceDisconnected(f"{device}: writing to the link failed ({exc})") from None


def link_error(device: str, where: str, exc: Exception) -> DeviceError:
    """The error a reader thread's failure becomes: a lost link, or a defect named as such."""
    if isinstance(exc, (serial.SerialException, OSError)):
        return DeviceDisconnected(f"{device}: the link to {where} is gone ({exc})")
    return DeviceError(f"{device}: the reader failed on the device's data ({type(exc).__name__}: {exc})")


class ByteReader:
    """A daemon thread reading a pyserial port in chunks until stopped.

    Each chunk goes to on_bytes; a transport error (the peer closed, the device was
    unplugged) or a bug in on_bytes goes to on_error once, and the thread ends.
    """

    def __init__(self, port, on_bytes, on_error, name: str):
        self._port, self._on_bytes, self._on_error = port, on_bytes, on_error
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        while not self._stopping.is_set():
            try:
                data = self._port.read(4096)
                if data:
                    self._on_bytes(data)
            except Exception as exc:  # noqa: BLE001 - every failure must reach the caller
                if not self._stopping.is_set():
                    self._on_error(exc)
                return

    def stop(self) -> None:
        self._stopping.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)


class SerialLink:
    """A driver's side of a serial line: the port on a pyserial URL, the ByteReader that
    hands its bytes to on_bytes, and commands written one at a time, each waiting for its
    reply. A transport error fails the driver's stream and the waiting command alike."""

    def __init__(self, url: str, baudrate: int, device: str, on_bytes, stream: StreamBuffer,
                 open_port=open_serial_url):
        self.url, self.baudrate, self.device = url, baudrate, device
        self.replies = Replies()
        self._on_bytes, self._stream = on_bytes, stream
        self._open_port = open_port  # (url, baudrate, device name) -> a pyserial port
        self._port = None
        self._reader: ByteReader | None = None
        self._command_lock = threading.Lock()

    @property
    def is_open(self) -> bool:
        return self._port is not None

    def open(self) -> None:
        self._port = self._open_port(self.url, self.baudrate, self.device)
        self._reader = ByteReader(self._port, self._on_bytes, self._on_error, f"{self.device} reader")
        self._reader.start()

    def close(self) -> None:
        self._reader.stop()
        self._port.close()
        self._port = None

    def exchange(self, data: bytes, matches, what: str, timeout_s: float, refuse: DeviceError | None = None):
        """Writes data and returns the first reply for which matches(reply) holds; on an open
        link, `refuse` (the driver's stream error that forbids commands) is raised instead."""
        if self._port is None:
            raise DeviceDisconnected(f"{self.device}: not open")
        if refuse is not None:
            raise refuse
        with self._command_lock:
            write_port(self._port, data, self.device)
            return self.replies.wait(matches, timeout_s, f"{self.device} {what}")

    def _on_error(self, exc: Exception) -> None:
        error = link_error(self.device, self.url, exc)
        self._stream.fail(error)
        self.replies.put(error)


class Replies:
    """Replies from the reader thread to the one caller waiting for a command's answer.

    A waiter skips replies that do not match; a late reply to a command that timed out
    is therefore at worst taken for the next identical command's, which says the same."""

    def __init__(self, keep: int = 64):
        self._queue: queue.Queue = queue.Queue(maxsize=keep)

    def put(self, reply) -> None:
        """Never blocks the reader: with nobody waiting, the oldest reply makes room."""
        while True:
            try:
                self._queue.put_nowait(reply)
                return
            except queue.Full:
                try:
                    self._queue.get_nowait()
                except queue.Empty:
                    pass

    def wait(self, matches, timeout_s: float, what: str):
        """The first reply for which matches(reply) holds; a DeviceError put here is raised."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            try:
                reply = self._queue.get(timeout=remaining)
            except queue.Empty:
                break
            if isinstance(reply, DeviceError):
                raise reply
            if matches(reply):
                return reply
        raise DeviceTimeout(f"{what}: no reply within {timeout_s:g} s (the device stopped answering)")


class SequenceCounter:
    """Counts samples missing from a stream of sequence numbers modulo `modulus`, and
    unwraps them into a running index. A repeated or older number is reported as None."""

    def __init__(self, modulus: int):
        self.modulus = modulus
        self._last: int | None = None
        self.index = -1

    def reset(self) -> None:
        self._last, self.index = None, -1

    def feed(self, seq: int) -> int | None:
        """Samples lost just before this one, or None to drop this one."""
        if self._last is None:
            self._last, self.index = seq, 0
            return 0
        step = (seq - self._last) % self.modulus
        if step == 0 or step > self.modulus // 2:
            return None
        self._last = seq
        self.index += step
        return step - 1


class DeviceTimeSync:
    """One device's clock -> the context's time base, by the line through the earliest
    arrivals so far. The map changes only as a window of device time closes, so that
    between two windows the host times keep the device's spacing exactly: the first
    reading sets the offset, each closed window's fastest arrival may correct it, and once
    the closed windows span RATE_SPAN_S the line has the rate too, refitted at each
    window's end (a rate from a shorter span is mostly the arrivals' noise). A map that
    moved back is slewed in, not stepped: host times never run backwards, at worst at half
    the device's pace until they meet the map (the acquisition needs increasing times).
    window_s=inf keeps the first reading's offset for good (stamps spaced exactly as the
    device's, for tests of a driver's stamps)."""

    SLEW = 0.5
    RATE_SPAN_S = 20.0

    def __init__(self, clock, window_s: float = WINDOW_S):
        self._clock, self._window_s = clock, window_s
        self._lock = threading.Lock()
        self._start: float | None = None
        self._window = 0
        self._fastest = (0.0, np.inf)  # the open window's earliest arrival: (device time, delay)
        self._closed_t: list[float] = []  # the closed windows' earliest arrivals
        self._closed_delay: list[float] = []
        self._map: ClockMap | None = None
        self._last: tuple[float, float] | None = None  # the last reading's (device time, host time)

    def stamp(self, t_device: float) -> tuple[float, float]:
        """(host time, host receive time) of a reading stamped t_device that arrives now."""
        t_received = float(self._clock.now())
        with self._lock:
            self._learn(t_device, t_received - t_device)
            t_host = float(self._map.to_host(t_device))
            if self._last is not None and t_device > self._last[0]:
                t_host = max(t_host, self._last[1] + self.SLEW * (t_device - self._last[0]))
            self._last = (t_device, t_host)
            return t_host, t_received

    def _learn(self, t_device: float, delay: float) -> None:
        if self._start is None:
            self._start, self._map = t_device, ClockMap(t_device, t_device + delay)
        window = int(np.floor((t_device - self._start) / self._window_s))
        if window > self._window:
            self._closed_t.append(self._fastest[0])
            self._closed_delay.append(self._fastest[1])
            if self._closed_t[-1] - self._closed_t[0] >= self.RATE_SPAN_S:
                self._map = line_through_envelope(self._closed_t, self._closed_delay)
            else:
                self._map = ClockMap(t_device, t_device + min(self._closed_delay))
            self._window, self._fastest = window, (t_device, delay)
        elif delay < self._fastest[1]:
            self._fastest = (t_device, delay)


def device_time_sync(context) -> DeviceTimeSync:
    """A device's time sync: its own, or the one all devices of a context share when they
    stamp on one clock (DeviceContext.one_device_clock)."""
    if context.one_device_clock:
        return context.shared.setdefault("device_time_sync", DeviceTimeSync(context.clock))
    return DeviceTimeSync(context.clock)


class StreamBuffer:
    """Readings between two reads, and the first error that ended the stream.

    The reader thread appends; the caller takes. An error is raised only once every
    reading before it has been taken, so nothing recorded before a fault is lost. A
    stream that stays silent longer than `silence_s` while expected fails with
    DeviceTimeout (the device stopped answering).
    """

    def __init__(self, width: int, device: str, max_rows: int = 200_000, watchdog_clock=time.monotonic):
        self._width, self._device, self._max_rows = width, device, max_rows
        self._now = watchdog_clock  # real time: the context's clock may run at an emulator's pace
        self._lock = threading.Lock()
        self._t: list[float] = []
        self._t_device: list[float] = []
        self._t_received: list[float] = []
        self._rows: list = []
        self._lost = 0
        self.error: DeviceError | None = None
        self._last_rx = self._now()
        self.expecting = False

    def touch(self) -> None:
        """Something arrived from the device: it is alive."""
        self._last_rx = self._now()

    def expect(self, on: bool) -> None:
        with self._lock:
            self.expecting = on
            self._last_rx = self._now()

    def append(self, t: float, row, lost: int = 0, t_device: float | None = None,
               t_received: float | None = None) -> None:
        """A reading at host time t; its raw device stamp and receive time, if it has them."""
        with self._lock:
            self._last_rx = self._now()
            if self.error is not None:  # the stream ended with its error; what follows is not kept
                return
            if len(self._t) >= self._max_rows:  # nobody reads: drop the oldest, count them as lost
                drop = len(self._t) // 2
                del self._t[:drop], self._t_device[:drop], self._t_received[:drop], self._rows[:drop]
                self._lost += drop
            self._t.append(t)
            self._t_device.append(t if t_device is None else t_device)
            self._t_received.append(t if t_received is None else t_received)
            self._rows.append(row)
            self._lost += lost

    def append_stamped(self, sync: DeviceTimeSync, t_device: float, row, lost: int = 0) -> None:
        """A reading the device stamped t_device that arrives now, mapped by its sync."""
        t_host, t_received = sync.stamp(t_device)
        self.append(t_host, row, lost, t_device, t_received)

    def fail(self, error: DeviceError) -> None:
        with self._lock:
            if self.error is None:
                self.error = error
                log.warning("%s", error)

    def end_before_close(self, stop, what: str) -> None:
        """Calls stop() to end what the device still sends, unless the stream already ended
        with an error: closing must not fail on a device that no longer answers."""
        if self.error is None and self.expecting:
            try:
                stop()
            except DeviceError as exc:
                log.info("%s: could not stop %s on close: %s", self._device, what, exc)

    def clear_error(self) -> None:
        """Forget a fault the device has cleared; a lost link stays lost."""
        with self._lock:
            if not isinstance(self.error, DeviceDisconnected):
                self.error = None
                self._last_rx = self._now()

    def take(self, silence_s: float) -> Taken:
        """What arrived since the last take; raises the stream's error once drained."""
        with self._lock:
            if (self.error is None and self.expecting
                    and self._now() - self._last_rx > silence_s):
                self.error = DeviceTimeout(f"{self._device}: nothing received for {silence_s:g} s "
                                           f"(the device stopped answering)")
            t, t_device, t_received, rows, lost = self._t, self._t_device, self._t_received, self._rows, self._lost
            self._t, self._t_device, self._t_received, self._rows, self._lost = [], [], [], [], 0
            if not t and self.error is not None:
                raise self.error
        return Taken(np.asarray(t, dtype=float), np.asarray(rows, dtype=float).reshape(len(t), self._width), lost,
                     np.asarray(t_device, dtype=float), np.asarray(t_received, dtype=float))


class Taken(NamedTuple):
    """A StreamBuffer's readings: host times (n,), rows (n, width), samples lost before them, and
    each reading's raw device stamp and host receive time (the host time where it has none)."""

    t: np.ndarray
    rows: np.ndarray
    lost: int
    t_device: np.ndarray
    t_received: np.ndarray
