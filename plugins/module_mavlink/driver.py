"""The MAVLink module: a flight controller's accelerometers as an AccelerometerModule, over
any link pymavlink opens (a serial port, udpin:, udpout:, tcp:) (docs/protocols/module-mavlink.md).

open() sends the ground station's heartbeat, waits for the vehicle's and picks the IMU
message it sends (HIGHRES_IMU, else SCALED_IMU, else RAW_IMU; or the one the setting
names) by MAV_CMD_SET_MESSAGE_INTERVAL; start() requests it at the wanted rate, stop()
stops it. A vehicle that ignores or refuses the command (a telemetry router, a log replay,
an older autopilot) but streams one of them unasked is recorded as it comes: open() measures
the rate from the messages' stamps, and says in `warnings` that the rate was not set.
Outputs are in the message's units (unit "counts": m/s^2, mg or raw, with
`nominal_per_g` their nominal scale), stamped with the message's time_usec on the
session's time base; the IMU's temperature (HIGHRES_IMU's `temperature`, the others'
extension) rides along as the blocks' temp_C, and HIGHRES_IMU's gyro (rad/s) as their gyro_dps
in deg/s. Messages the vehicle's sequence numbers skip are counted as lost;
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
    DeviceTimeout,
    MonotonicClock,
    OutputBlock,
    ProtocolError,
    on_every_sample,
)
from triadcal.plugins.wire import READ_TIMEOUT_S, DeviceTimeSync, SerialLink, StreamBuffer

from . import protocol as p
from .unasked import UnaskedStreams

log = logging.getLogger(__name__)

PLUGIN = "module_mavlink"
GCS_SYSTEM, GCS_COMPONENT = 255, mavlink.MAV_COMP_ID_MISSIONPLANNER  # the host, as ground stations call themselves
HEARTBEAT_WAIT_S = 1.5  # at least: a vehicle's HEARTBEAT comes once a second, and the first may go before we listen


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
        self._samples = StreamBuffer(7, name)  # the accelerations, the IMU's temperature and its gyro (deg/s)
        self._link = SerialLink(url, baudrate, name, self._on_bytes, self._samples, open_port)
        self._vehicle: tuple[int, int] | None = None  # (system, component) of its heartbeat
        self._unasked = UnaskedStreams()
        self._sets_rate = True  # False: a vehicle that ignores or refuses the interval command
        self.warnings: tuple[str, ...] = ()  # set by open()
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
        self._vehicle, self.message, self._unasked, self._sets_rate = None, None, UnaskedStreams(), True
        self.warnings = ()
        self._link.open()
        try:
            beat = self._heartbeat()
            self._vehicle = (beat.get_srcSystem(), beat.get_srcComponent())
            self.info = DeviceInfo("module", PLUGIN, p.vehicle_model(beat), f"system {self._vehicle[0]}")
            self.message = self._choose_message()
        except DeviceError:
            self.close()
            raise
        self.nominal_per_g = self.message.nominal_per_g or self.raw_per_g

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
        temp, gyro = taken.rows[:, 3], taken.rows[:, 4:7]
        return OutputBlock(taken.t, taken.rows[:, :3], self.unit, taken.lost, taken.t_device, taken.t_received,
                           on_every_sample(temp), on_every_sample(gyro))

    # --- commands ---

    def _heartbeat(self):
        wait_s = max(self.timeout_s, HEARTBEAT_WAIT_S)
        try:
            return self._send(p.heartbeat(), lambda m: m.get_type() == "HEARTBEAT" and m.type != mavlink.MAV_TYPE_GCS,
                              "HEARTBEAT", wait_s)
        except DeviceTimeout:
            raise DeviceTimeout(f"{self.name}: no HEARTBEAT from a vehicle on {self.url} within {wait_s:g} s") from None

    def _choose_message(self) -> p.ImuMessage:
        """The first candidate the vehicle accepts the interval command for, asked to stay silent until
        start(); else the first it streams unasked."""
        candidates = list(p.IMU_MESSAGES.values()) if self.wanted == "auto" else [p.IMU_MESSAGES[self.wanted]]
        refused, unanswered = [], ""
        for candidate in candidates:
            try:
                result = self._interval(candidate.id, p.DISABLE)
            except DeviceTimeout:
                unanswered = f"gave no reply within {self.timeout_s:g} s"
                break  # a vehicle that ignores one command ignores the next
            if result == mavlink.MAV_RESULT_ACCEPTED:
                self.sample_rate_hz = self.rate_hz
                return candidate
            refused.append(f"{candidate.name} {p.result_text(result)}")
        why = ", then ".join(filter(None, [f"answered {', '.join(refused)}" if refused else "", unanswered]))
        return self._as_it_comes(candidates, why)

    def _as_it_comes(self, candidates: list[p.ImuMessage], why: str) -> p.ImuMessage:
        """The first candidate the vehicle streams unasked, at the rate its stamps show, with the warning."""
        streamed = self._unasked.first_streaming([c.id for c in candidates], self.timeout_s)
        if streamed is None:
            names = [c.name for c in candidates]
            listed = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} or {names[-1]}"
            raise DeviceError(f"{self.name}: the vehicle sends no IMU message: asked by SET_MESSAGE_INTERVAL, it "
                              f"{why}; unasked, it sent no {listed} within {self.timeout_s:g} s")
        message = p.IMU_BY_ID[streamed]
        rate = self._unasked.rate_hz(streamed)
        if rate is None:
            raise DeviceError(f"{self.name}: the vehicle sends {message.name} unasked, but its time stamps do not "
                              f"advance: no rate to record it at")
        self._sets_rate, self.sample_rate_hz = False, rate
        self.warnings = (f"{self.name}: the vehicle did not set the rate of {message.name} (asked by "
                         f"SET_MESSAGE_INTERVAL, it {why}): recording {message.name} as it comes, {rate:.4g} Hz "
                         f"measured against the {self.rate_hz:g} Hz asked",)
        log.info("%s", self.warnings[0])
        return message

    def _request(self, interval: float, what: str) -> None:
        if not self._sets_rate:
            return  # its stream comes whatever is asked: start() and stop() only keep it or not
        result = self._interval(self.message.id, interval)
        if result != mavlink.MAV_RESULT_ACCEPTED:
            raise DeviceError(f"{self.name}: the vehicle refused to {what} {self.message.name}: "
                              f"{p.result_text(result)}")

    def _interval(self, message_id: int, interval: float) -> int:
        command = p.set_message_interval(*self._vehicle, message_id, interval)
        return self._send(command, p.is_interval_ack, "SET_MESSAGE_INTERVAL").result

    def _send(self, msg, matches, what: str, timeout_s: float | None = None):
        error = self._samples.error
        refuse = error if isinstance(error, DeviceDisconnected) else None  # a fault still lets the stop through
        return self._link.exchange(self._encoder.encode(msg), matches, what, timeout_s or self.timeout_s, refuse)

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
            elif msg.get_msgId() in p.IMU_BY_ID:
                if self._vehicle is not None:
                    self._unasked.add(msg.get_msgId(), p.imu_sample(msg).t_s)
            else:
                self._link.replies.put(msg)
        if self._decoder.bad > max(bad_before, self.max_bad_messages):
            self._samples.fail(ProtocolError(f"{self.name}: {self._decoder.bad} bad MAVLink messages (garbage or CRC "
                                             f"errors), {self.max_bad_messages} tolerated"))

    def _on_sample(self, sample: p.ImuSample) -> None:
        lost, self._lost_counted = self._decoder.lost - self._lost_counted, self._decoder.lost
        self._samples.append_stamped(self._time, sample.t_s, (*sample.acc, sample.temp_C, *sample.gyro_dps), lost)
