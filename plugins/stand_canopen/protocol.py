"""What the CANopen stand needs of CiA 301 and CiA 402, as pure functions on numbers and bytes
(docs/protocols/stand-canopen.md): the drive's state from its statusword, the controlwords
that move it, the process data of its PDOs, and encoder counts. Node ids and EMCY codes in
words are every CANopen device's (plugins.canopen_protocol).

Nothing here needs python-can or canopen; the decoders raise ProtocolError, and only that.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from triadcal.plugins.api import ProtocolError, StandLimits

# Object dictionary (CiA 301 communication, CiA 402 drive profile).
OD_IDENTITY = 0x1018  # sub 2 product code, 3 revision, 4 serial number
OD_CYCLE_PERIOD = 0x1006  # us between two SYNCs
OD_PRODUCER_HEARTBEAT = 0x1017  # ms
OD_TPDO1_COMM = 0x1800  # sub 2: transmission type (1: every SYNC)
OD_ERROR_CODE = 0x603F
OD_CONTROLWORD = 0x6040
OD_STATUSWORD = 0x6041
OD_QUICK_STOP_OPTION = 0x605A
OD_MODE = 0x6060
OD_MODE_DISPLAY = 0x6061
OD_POSITION_ACTUAL = 0x6064
OD_FOLLOWING_ERROR_WINDOW = 0x6065
OD_TARGET_POSITION = 0x607A
OD_SOFTWARE_LIMIT = 0x607D  # sub 1 min, 2 max (counts)
OD_MAX_PROFILE_VELOCITY = 0x607F  # counts/s
OD_ENCODER_RESOLUTION = 0x608F  # sub 1 encoder increments per sub 2 motor revolutions
OD_MAX_ACCELERATION = 0x60C5  # counts/s^2
OD_DIGITAL_INPUTS = 0x60FD

# COB-ID function codes (identifier = code + node id).
SYNC_ID = 0x080
EMCY = 0x080
TPDO1 = 0x180
RPDO1 = 0x200

MODE_CYCLIC_SYNC_POSITION = 8

# Controlwords of the CiA 402 state machine.
CW_SHUTDOWN = 0x0006
CW_SWITCH_ON = 0x0007
CW_ENABLE_OPERATION = 0x000F
CW_QUICK_STOP = 0x0002
CW_FAULT_RESET = 0x0080
ENABLE_SEQUENCE = (CW_SHUTDOWN, CW_SWITCH_ON, CW_ENABLE_OPERATION)

# Statusword bits.
SW_FAULT = 1 << 3
SW_QUICK_STOP = 1 << 5  # 0: quick stop active
SW_WARNING = 1 << 7
SW_INTERNAL_LIMIT = 1 << 11
SW_FOLLOWING_ERROR = 1 << 13  # cyclic synchronous position mode

# Digital inputs (0x60FD).
DI_NEGATIVE_LIMIT = 1 << 0
DI_POSITIVE_LIMIT = 1 << 1

# The state machine's states by (mask, value) of the statusword.
_STATES = (
    (0x004F, 0x0000, "not ready to switch on"),
    (0x004F, 0x0040, "switch on disabled"),
    (0x006F, 0x0021, "ready to switch on"),
    (0x006F, 0x0023, "switched on"),
    (0x006F, 0x0027, "operation enabled"),
    (0x006F, 0x0007, "quick stop active"),
    (0x004F, 0x000F, "fault reaction active"),
    (0x004F, 0x0008, "fault"),
)
STATUSWORDS = {"switch on disabled": 0x0250, "ready to switch on": 0x0231, "switched on": 0x0233,
               "operation enabled": 0x0237, "quick stop active": 0x0217, "fault": 0x0218}  # bit 4, 9 set as drives do

def drive_state(statusword: int) -> str:
    """The CiA 402 state a statusword shows."""
    for mask, value, name in _STATES:
        if statusword & mask == value:
            return name
    return "unknown state"


def statusword_problem(statusword: int) -> str | None:
    """Why a drive with this statusword must stop, or None: fault, following error, internal limit."""
    if statusword & SW_FAULT:
        return "drive fault"
    if statusword & SW_FOLLOWING_ERROR:
        return "following error"
    if statusword & SW_INTERNAL_LIMIT:
        return "internal limit active (limit switch or software limit)"
    return None


def digital_inputs_problem(inputs: int) -> str | None:
    if inputs & DI_NEGATIVE_LIMIT:
        return "negative limit switch"
    if inputs & DI_POSITIVE_LIMIT:
        return "positive limit switch"
    return None


# --- process data ------------------------------------------------------------------

@dataclass(frozen=True)
class DriveSample:
    """TPDO1: position actual value (counts) and statusword, sent on every SYNC."""
    position_counts: int
    statusword: int


def decode_tpdo(data: bytes) -> DriveSample:
    data = bytes(data)
    if len(data) != 6:
        raise ProtocolError(f"TPDO1 has {len(data)} data bytes, expected 6 (0x6064 i32, 0x6041 u16)")
    return DriveSample(*struct.unpack("<iH", data))


def encode_tpdo(sample: DriveSample) -> bytes:
    return struct.pack("<iH", sample.position_counts, sample.statusword & 0xFFFF)


@dataclass(frozen=True)
class Setpoint:
    """RPDO1, sent before each SYNC: the target position (counts) for the next SYNC and that
    SYNC's time on the host's clock (0x1013 high resolution time stamp, us, wrapping at 2^32)."""
    target_counts: int
    stamp_us: int


def decode_rpdo(data: bytes) -> Setpoint:
    data = bytes(data)
    if len(data) != 8:
        raise ProtocolError(f"RPDO1 has {len(data)} data bytes, expected 8 (0x607A i32, 0x1013 u32)")
    return Setpoint(*struct.unpack("<iI", data))


def encode_rpdo(setpoint: Setpoint) -> bytes:
    return struct.pack("<iI", setpoint.target_counts, setpoint.stamp_us % 2**32)


def stamp_us(t_s: float) -> int:
    return round(t_s * 1e6) % 2**32


def unwrap_stamp(stamp: int, near_s: float) -> float:
    """The time in s of a wrapping us stamp, the one nearest to near_s."""
    delta = (stamp - stamp_us(near_s) + 2**31) % 2**32 - 2**31
    return near_s + delta * 1e-6


def encode_sync(counter: int) -> bytes:
    """A SYNC with its counter (1..240, CiA 301)."""
    return bytes([(counter - 1) % 240 + 1])


def sync_counter(data: bytes) -> int | None:
    """The counter of a SYNC frame, or None for a SYNC without one."""
    data = bytes(data)
    if not data:
        return None
    if len(data) != 1 or not 1 <= data[0] <= 240:
        raise ProtocolError(f"SYNC frame {data.hex()} is not empty nor one counter byte 1..240")
    return data[0]


# --- encoder counts ----------------------------------------------------------------

_I32 = 2**31


def to_counts(angle_rad: float, counts_per_turn: float) -> int:
    counts = int(round(angle_rad / (2 * np.pi) * counts_per_turn))
    if not -_I32 <= counts < _I32:
        raise ProtocolError(f"{np.degrees(angle_rad):g} deg is {counts} counts: beyond the drive's 32-bit position")
    return counts


def to_rad(counts, counts_per_turn: float):
    return np.asarray(counts, dtype=float) * (2 * np.pi / counts_per_turn)


def counts_per_turn(increments: int, revolutions: int) -> float:
    """0x608F: encoder increments per motor revolutions (one motor turn per stand turn)."""
    if increments <= 0 or revolutions <= 0:
        raise ProtocolError(f"position encoder resolution {increments}/{revolutions} is not positive")
    return increments / revolutions


@dataclass(frozen=True)
class AxisLimits:
    """One drive's limits in counts: 0x607F, 0x60C5, 0x607D."""
    max_velocity: int
    max_acceleration: int
    min_position: int
    max_position: int


def stand_limits(axes: tuple[AxisLimits, AxisLimits], counts: tuple[float, float]) -> StandLimits:
    """The stand's limits: the slower axis's peaks; a software limit at the i32 extremes is none."""
    rate = min(to_rad(a.max_velocity, c) for a, c in zip(axes, counts))
    acc = min(to_rad(a.max_acceleration, c) for a, c in zip(axes, counts))
    if rate <= 0 or acc <= 0:
        raise ProtocolError("a drive reports a max profile velocity or max acceleration that is not positive")
    spans = []
    for axis, (a, c) in enumerate(zip(axes, counts)):
        if a.min_position <= -_I32 and a.max_position >= _I32 - 1:
            spans.append(None)
        elif a.min_position >= a.max_position:
            raise ProtocolError(f"the lambda{axis + 1} drive reports an empty software position limit")
        else:
            spans.append((float(to_rad(a.min_position, c)), float(to_rad(a.max_position, c))))
    return StandLimits(float(rate), float(acc), spans[0], spans[1])
