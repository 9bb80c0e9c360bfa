"""The MAVLink module: a flight controller's accelerometers as an AccelerometerModule, over
any link pymavlink opens (a serial port, udpin:, udpout:, tcp:) (docs/protocols/module-mavlink.md).

open() sends the ground station's heartbeat, waits for the vehicle's and picks the IMU
message it sends (HIGHRES_IMU, else SCALED_IMU, else RAW_IMU; or the one the setting
names) by MAV_CMD_SET_MESSAGE_INTERVAL; start() requests it at the wanted rate, stop()
stops it. Outputs are in the message's units (unit "counts": m/s^2, mg or raw, with
`nominal_per_g` their nominal scale), stamped with the message's time_usec on the
session's time base. Messages the vehicle's sequence numbers skip are counted as lost;
garbage (bytes that are no message, bad CRCs) is counted, and beyond max_bad_messages
ends the stream with a ProtocolError.
"""
from __future__ import annotations

import logging

import serial
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from triadcal.plugins.api import (
    AccelerometerModule,
    DeviceDisconnected,
    DeviceError,
    DeviceInfo,
    MonotonicClock,
    OutputBlock,
    ProtocolError,
)
from triadcal.plugins.wire import READ_TIMEOUT_S, DeviceTimeSync, SerialLink, StreamBuffer

from . import protocol as p

log = logging.getLogger(__name__)

PLUGIN = "module_mavlink"
GCS_SYSTEM, GCS_COMPONENT = 255, mavlink.MAV_COMP_ID_MISSIONPLANNER  # the host, as ground stations call themselves


class MavlinkPort:
    """A pymavlink connection as the pyserial-like port a SerialLink reads: bytes in, bytes out."""

    def __init__(self, connection):
        self._connection = connection

    def read(self, size: int) -> bytes:
        if not self._connection.select(READ_TIMEOUT_S):
            return b""
        return bytes(self._connection.recv(size) or b"")  # a UDP link returns "" when nothing came

    def write(self, data: bytes) -> None:
        self._connection.write(data)

    def close(self) -> None:
        self._connection.close()


def open_mavlink_port(url: str, baudrate: int, device: str) -> MavlinkPort:
    if not url:
        raise DeviceError(f"{device}: no link set (the setting 'url': a serial port, udpin:HOST:PORT, "
                          "udpout:HOST:PORT or tcp:HOST:PORT)")
    try:
        return MavlinkPort(mavutil.mavlink_connection(url, baud=baudrate, source_system=GCS_SYSTEM,
                                                      source_component=GCS_COMPONENT))
    except (serial.SerialException, OSError, ValueError) as exc:
        raise DeviceDisconnected(f"{device}: cannot open {url}: {exc}") from None


class MavlinkModule(AccelerometerModule):
    unit = "counts"

    def __init__(self, url: str, *, baudrate: int = 115200, message: str = "auto", rate_hz: float = 200.0,
                 raw_per_g: float = 4096.0, timeout_s: float = 1.0, max_bad_messages: int = 10,
                 time_sync: DeviceTimeSync | None = None, open_port=open_mavlink_port, name: str = "mavlink"):
        self.url, self.name, self.timeout_s = url, name, float(timeout_s)
        self.wanted, self.rate_hz, self.raw_per_g = message, float(rate_hz), float(raw_per_g)
        self.max_bad_messages = int(max_bad_messages)
        self.info = DeviceInfo("module", PLUGIN)
        self.sample_rate_hz = float("nan")  # set by open()
        self.message: p.ImuMessage | None = None  # the one the vehicle sends, chosen by open()
        self.nominal_per_g: float | None = None  # outputs per g of that message's unit, set by open()
        self._time = time_sync or DeviceTimeSync(MonotonicClock())
        self._decoder = p.Decoder()
        self._encoder = p.Encoder(GCS_SYSTEM, GCS_COMPONENT)
        self._samples = StreamBuffer(3, name)
        self._link = SerialLink(url, baudrate, name, self._on_bytes, self._samples, open_port)
        self._vehicle: tuple[int, int] | None = None  # (system, component) of its heartbeat
        self._streaming = False
        self._lost_counted = 0
        self._bad_reported = 0

    @property
    def bad_messages(self) -> int:
        return self._decoder.bad

    @property
    def lost_messages(self) -> int:
        return self._decoder.lost

    def open(self) -> None:
        self._link.open()
        try:
            beat = self._send(p.heartbeat(), lambda m: m.get_type() == "HEARTBEAT" and m.type != mavlink.MAV_TYPE_GCS,
                              "HEARTBEAT")
            self._vehicle = (beat.get_srcSystem(), beat.get_srcComponent())
            self.info = DeviceInfo("module", PLUGIN, p.vehicle_model(beat), f"system {self._vehicle[0]}")
            self.message = self._choose_message()
        except DeviceError:
            self.close()
            raise
        self.nominal_per_g = self.message.nominal_per_g or self.raw_per_g
        self.sample_rate_hz = self.rate_hz

    def close(self) -> None:
        if not self._link.is_open:
            return
        self._samples.end_before_close(self.stop, "the IMU message")
        self._link.close()
        if self._decoder.bad or self._decoder.lost:
            log.info("%s: %d bad MAVLink messages and %d lost ones on this link", self.name, self._decoder.bad,
                     self._decoder.lost)

    def start(self) -> None:
        self._streaming = True
        self._request(p.interval_us(self.rate_hz), "start")
        self._samples.expect(True)

    def stop(self) -> None:
        self._samples.expect(False)
        self._streaming = False  # what the vehicle still sends until it takes the command is not kept
        self._request(p.DISABLE, "stop")

    def read_outputs(self) -> OutputBlock:
        if self._decoder.bad > self._bad_reported:
            self._bad_reported = self._decoder.bad
            log.warning("%s: %d bad MAVLink messages (garbage or CRC errors) so far", self.name, self._decoder.bad)
        taken = self._samples.take(self.timeout_s)
        return OutputBlock(taken.t, taken.rows, self.unit, taken.lost, taken.t_device, taken.t_received)

    # --- commands ---

    def _choose_message(self) -> p.ImuMessage:
        """The first candidate the vehicle accepts the interval command for, asked to stay silent until start()."""
        refused = []
        for candidate in (p.IMU_MESSAGES.values() if self.wanted == "auto" else [p.IMU_MESSAGES[self.wanted]]):
            result = self._interval(candidate.id, p.DISABLE)
            if result == mavlink.MAV_RESULT_ACCEPTED:
                return candidate
            refused.append(f"{candidate.name} {p.result_text(result)}")
        raise DeviceError(f"{self.name}: the vehicle sends no IMU message it was asked for ({', '.join(refused)})")

    def _request(self, interval: float, what: str) -> None:
        result = self._interval(self.message.id, interval)
        if result != mavlink.MAV_RESULT_ACCEPTED:
            raise DeviceError(f"{self.name}: the vehicle refused to {what} {self.message.name}: "
                              f"{p.result_text(result)}")

    def _interval(self, message_id: int, interval: float) -> int:
        command = p.set_message_interval(*self._vehicle, message_id, interval)
        return self._send(command, p.is_interval_ack, "SET_MESSAGE_INTERVAL").result

    def _send(self, msg, matches, what: str):
        error = self._samples.error
        refuse = error if isinstance(error, DeviceDisconnected) else None  # a fault still lets the stop through
        return self._link.exchange(self._encoder.encode(msg), matches, what, self.timeout_s, refuse)

    # --- the link (the reader thread) ---

    def _on_bytes(self, data: bytes) -> None:
        bad_before = self._decoder.bad
        for msg in self._decoder.feed(data):
            sender = (msg.get_srcSystem(), msg.get_srcComponent())
            if self._vehicle is not None and sender != self._vehicle:
                continue  # another system or component on the link
            if self.message is not None and msg.get_msgId() == self.message.id:
                if self._streaming:
                    self._on_sample(p.imu_sample(msg))
            else:
                self._link.replies.put(msg)
        if self._decoder.bad > max(bad_before, self.max_bad_messages):
            self._samples.fail(ProtocolError(f"{self.name}: {self._decoder.bad} bad MAVLink messages (garbage or CRC "
                                             f"errors), {self.max_bad_messages} tolerated"))

    def _on_sample(self, sample: p.ImuSample) -> None:
        lost, self._lost_counted = self._decoder.lost - self._lost_counted, self._decoder.lost
        self._samples.append_stamped(self._time, sample.t_s, sample.acc, lost)
