"""What the CANopen devices (the stand's CiA 402 drives, the CiA 410 inclinometer) share of
CiA 301, as pure functions on numbers and bytes: node ids, and EMCY frames in words.

Nothing here needs python-can or canopen; the decoder raises ProtocolError, and only that.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from .api import ProtocolError

# EMCY error codes (CiA 301 classes, CiA 402 specifics); the most specific entry that matches wins.
EMCY_TEXT = {
    0x0000: "error reset",
    0x1000: "generic error",
    0x2000: "current",
    0x2310: "continuous over-current",
    0x3000: "voltage",
    0x3210: "DC link over-voltage",
    0x3220: "DC link under-voltage",
    0x4000: "temperature",
    0x4310: "drive over-temperature",
    0x5000: "device hardware",
    0x5441: "negative limit switch",
    0x5442: "positive limit switch",
    0x6000: "device software",
    0x7000: "additional modules",
    0x7300: "sensor",
    0x7305: "incremental encoder fault",
    0x8000: "monitoring",
    0x8100: "communication",
    0x8110: "CAN overrun",
    0x8120: "CAN error passive",
    0x8130: "life guard or heartbeat error",
    0x8140: "recovered from bus off",
    0x8611: "following error",
    0x8612: "reference limit",
    0x9000: "external error",
    0xF000: "additional functions",
    0xFF00: "device specific",
}


def check_node(node: int) -> int:
    if not 1 <= int(node) <= 127:
        raise ValueError(f"CANopen node id must be 1..127, got {node}")
    return int(node)


@dataclass(frozen=True)
class Emergency:
    code: int
    register: int
    data: bytes

    def text(self) -> str:
        return f"EMCY 0x{self.code:04X} {emcy_text(self.code)} (error register 0x{self.register:02X})"


def emcy_text(code: int) -> str:
    """The error code's meaning: the exact code's, else its class's (0xXX00, 0xX000)."""
    for key in (code, code & 0xFFF0, code & 0xFF00, code & 0xF000):
        if key in EMCY_TEXT:
            return EMCY_TEXT[key]
    return "unknown error"


def decode_emcy(data: bytes) -> Emergency:
    data = bytes(data)
    if len(data) != 8:
        raise ProtocolError(f"EMCY frame has {len(data)} data bytes, expected 8")
    code, register = struct.unpack_from("<HB", data)
    return Emergency(code, register, data[3:])


def encode_emcy(code: int, register: int = 0x01, data: bytes = b"") -> bytes:
    return struct.pack("<HB5s", code, register, data)
