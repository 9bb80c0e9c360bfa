"""What the CANopen inclinometer needs of CiA 410, as pure functions on numbers and bytes
(docs/protocols/level-canopen.md): the object dictionary's slope objects, the resolution
that scales them, and TPDO1's process data (both 16-bit slopes).

EMCY frames are CiA 301's, in words as every CANopen device's (plugins.canopen_protocol).
Nothing here needs python-can or canopen; the decoders raise ProtocolError, and only that.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from triadcal.plugins.api import ProtocolError

# Object dictionary (CiA 301 communication, CiA 410 inclinometer profile).
OD_IDENTITY = 0x1018  # sub 2 product code, 3 revision, 4 serial number
OD_PRODUCER_HEARTBEAT = 0x1017  # ms
OD_TPDO1_COMM = 0x1800  # sub 2 transmission type, sub 5 event timer (ms)
OD_RESOLUTION = 0x6000  # u16, in 0.001 deg: 1, 10, 100 or 1000
OD_SLOPE_LONG = 0x6010  # i16, slope long16 in resolution steps
OD_SLOPE_LATERAL = 0x6020  # i16, slope lateral16

TPDO1 = 0x180  # COB-ID function code (identifier = code + node id)
TRANSMISSION_EVENT = 0xFE  # TPDO1 sent by its event timer
RESOLUTIONS_MDEG = (1, 10, 100, 1000)
AXES = {"long": OD_SLOPE_LONG, "lateral": OD_SLOPE_LATERAL}


@dataclass(frozen=True)
class Slopes:
    """TPDO1: slope long16 and slope lateral16, in resolution steps."""
    long_steps: int
    lateral_steps: int

    def along(self, axis: str) -> int:
        return self.long_steps if axis == "long" else self.lateral_steps


def decode_slopes(data: bytes) -> Slopes:
    data = bytes(data)
    if len(data) != 4:
        raise ProtocolError(f"TPDO1 has {len(data)} data bytes, expected 4 (0x6010 i16, 0x6020 i16)")
    return Slopes(*struct.unpack("<hh", data))


def encode_slopes(slopes: Slopes) -> bytes:
    return struct.pack("<hh", slopes.long_steps, slopes.lateral_steps)


def resolution_deg(value: int) -> float:
    """0x6000 in degrees per step; ProtocolError for a value CiA 410 does not define."""
    if value not in RESOLUTIONS_MDEG:
        raise ProtocolError(f"resolution 0x6000 = {value}: CiA 410 defines {', '.join(map(str, RESOLUTIONS_MDEG))} "
                            "(0.001 deg steps)")
    return value * 1e-3


def to_steps(slope_deg: float, resolution: float) -> int:
    """A slope in resolution steps, clipped to the i16 range as a sensor saturates."""
    return max(-2**15, min(2**15 - 1, round(slope_deg / resolution)))
