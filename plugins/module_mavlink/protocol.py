"""What the MAVLink module needs of MAVLink 2 (common dialect), on pymavlink's own encoder
and decoder (docs/protocols/module-mavlink.md): the IMU messages it records, their units
and nominal scales, the command that sets a message's rate, and a decoder that counts
garbage and sequence gaps instead of raising.

Pure functions on bytes and messages: no port, no socket, no thread.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from triadcal.plugins.wire import SequenceCounter

G_MPS2 = 9.80665  # standard gravity: HIGHRES_IMU's m/s^2 per g


@dataclass(frozen=True)
class ImuMessage:
    """An IMU message of the common dialect: its id, the unit of its accelerations and their nominal scale."""
    name: str
    id: int
    unit: str
    nominal_per_g: float | None  # None: RAW_IMU's, a property of the vehicle's sensor (the setting raw_per_g)


IMU_MESSAGES = {m.name: m for m in (
    ImuMessage("HIGHRES_IMU", mavlink.MAVLINK_MSG_ID_HIGHRES_IMU, "m/s^2", G_MPS2),
    ImuMessage("SCALED_IMU", mavlink.MAVLINK_MSG_ID_SCALED_IMU, "mg", 1000.0),
    ImuMessage("RAW_IMU", mavlink.MAVLINK_MSG_ID_RAW_IMU, "raw", None),
)}
IMU_BY_ID = {m.id: m for m in IMU_MESSAGES.values()}
DISABLE = -1  # MAV_CMD_SET_MESSAGE_INTERVAL's interval that stops a message


NO_GYRO = (math.nan, math.nan, math.nan)
# HIGHRES_IMU's fields_updated: bits 3..5 say xgyro, ygyro, zgyro hold readings (HIGHRES_IMU_UPDATED_*GYRO).
HIGHRES_GYRO_FIELDS = 0b111000


@dataclass(frozen=True)
class ImuSample:
    t_s: float  # the vehicle's clock: time_usec (SCALED_IMU: time_boot_ms)
    acc: tuple[float, float, float]  # in the message's unit
    temp_C: float = field(default=math.nan, compare=False)  # the IMU's temperature; NaN: the message holds none
    gyro_dps: tuple[float, float, float] = field(default=NO_GYRO, compare=False)  # NaN: no gyro in the message


def imu_sample(msg) -> ImuSample:
    """The time, accelerations (in the message's own units), temperature and gyro of an IMU message."""
    t_s = msg.time_boot_ms * 1e-3 if msg.get_msgId() == mavlink.MAVLINK_MSG_ID_SCALED_IMU else msg.time_usec * 1e-6
    return ImuSample(t_s, (float(msg.xacc), float(msg.yacc), float(msg.zacc)), imu_temperature_C(msg),
                     imu_gyro_dps(msg))


def imu_gyro_dps(msg) -> tuple[float, float, float]:
    """HIGHRES_IMU's xgyro..zgyro, rad/s by the MAVLink definition, in deg/s, where its fields_updated
    says it holds all three; SCALED_IMU's and RAW_IMU's gyro fields cannot say they are empty (and
    RAW_IMU's scale is the vehicle's), so they give none."""
    if msg.get_msgId() != mavlink.MAVLINK_MSG_ID_HIGHRES_IMU or msg.fields_updated & HIGHRES_GYRO_FIELDS \
            != HIGHRES_GYRO_FIELDS:
        return NO_GYRO
    x, y, z = (math.degrees(float(v)) for v in (msg.xgyro, msg.ygyro, msg.zgyro))
    return x, y, z


def imu_temperature_C(msg) -> float:
    """HIGHRES_IMU's `temperature` (deg C); SCALED_IMU's and RAW_IMU's MAVLink 2 extension
    (cdeg C, 0 meaning the IMU gives none, 1 for 0 deg C); NaN when there is none."""
    if msg.get_msgId() == mavlink.MAVLINK_MSG_ID_HIGHRES_IMU:
        return float(msg.temperature)
    centi = getattr(msg, "temperature", 0)
    return centi / 100.0 if centi else math.nan


def interval_us(rate_hz: float) -> float:
    if not rate_hz > 0:
        raise ValueError(f"a message rate must be positive, got {rate_hz:g} Hz")
    return 1e6 / rate_hz


def set_message_interval(target_system: int, target_component: int, message_id: int, interval: float):
    """MAV_CMD_SET_MESSAGE_INTERVAL: param1 the message id, param2 the interval in us (-1: stop)."""
    return mavlink.MAVLink_command_long_message(target_system, target_component,
                                                mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, float(message_id),
                                                float(interval), 0, 0, 0, 0, 0)


def is_interval_ack(msg) -> bool:
    return msg.get_type() == "COMMAND_ACK" and msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL


def result_text(result: int) -> str:
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry is not None else f"result {result}"


def heartbeat(gcs: bool = True):
    """A ground station's heartbeat (the host's), or an autopilot's (the emulator's)."""
    if gcs:
        return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                 mavlink.MAV_STATE_ACTIVE, 3)
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_GENERIC, 0, 0,
                                             mavlink.MAV_STATE_STANDBY, 3)


def vehicle_model(msg) -> str:
    """'<autopilot> <type>' of a HEARTBEAT, in words."""
    autopilot = mavlink.enums["MAV_AUTOPILOT"].get(msg.autopilot)
    kind = mavlink.enums["MAV_TYPE"].get(msg.type)
    return " ".join(e.name for e in (autopilot, kind) if e is not None) or "MAVLink vehicle"


class Encoder:
    """Messages to bytes as one system and component, with MAVLink's sequence number."""

    def __init__(self, system: int, component: int):
        self._mav = mavlink.MAVLink(None, system, component)

    def encode(self, msg) -> bytes:
        data = bytes(msg.pack(self._mav))
        self._mav.seq = (self._mav.seq + 1) % 256
        return data


class Decoder:
    """Bytes to messages with pymavlink's parser (robust: garbage is counted, never raised).

    `bad` counts what failed to parse (bytes that are no message, a bad CRC); `lost` counts
    the messages a sender's sequence numbers skipped, per sender (system, component)."""

    def __init__(self):
        self._mav = mavlink.MAVLink(None, 255, 190)
        self._mav.robust_parsing = True
        self._seq: dict[tuple[int, int], SequenceCounter] = {}
        self.bad = 0
        self.lost = 0

    def feed(self, data: bytes) -> list:
        """The whole messages in data (with what came before), in order."""
        messages = []
        for msg in self._mav.parse_buffer(bytes(data)) or []:
            if msg.get_type() == "BAD_DATA":
                self.bad += 1
                continue
            sender = (msg.get_srcSystem(), msg.get_srcComponent())
            gap = self._seq.setdefault(sender, SequenceCounter(256)).feed(msg.get_seq())
            self.lost += gap or 0
            messages.append(msg)
        return messages
