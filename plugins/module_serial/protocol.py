"""The accelerometer module's binary frames (docs/protocols/module-serial.md), as pure functions.

A frame is SYNC (A5 5A) | type u8 | length u8 | payload | CRC-16 (little-endian), the CRC
being CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over type, length and payload.
`decode_frames` never raises: it returns the good frames, counts the bad ones and the
skipped bytes, and resynchronises on the next sync word after a bad CRC. The payload
parsers raise ProtocolError, and only that.
"""
from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass

from triadcal.plugins.api import ProtocolError

SYNC = b"\xa5\x5a"
HEADER = 4  # sync, type, length
MAX_PAYLOAD = 64
MAX_FRAME = HEADER + MAX_PAYLOAD + 2

# Frame types. Module -> host:
SAMPLE = 0x01
INFO = 0x02
ACK = 0x03
# Host -> module:
START = 0x10
STOP = 0x11
INFO_REQUEST = 0x12
SET_RATE = 0x13
COMMANDS = {START: "START", STOP: "STOP", INFO_REQUEST: "INFO", SET_RATE: "SET_RATE"}

# ACK status codes.
ACK_OK = 0
ACK_STATUS = {0: "ok", 1: "unknown command", 2: "bad payload", 3: "rate not supported"}

_SAMPLE = struct.Struct("<IQiii")  # seq, device time in us, three channels in counts
_INFO = struct.Struct("<II")  # sample rate in mHz, LSB in nV
_ACK = struct.Struct("<BB")  # command type, status
_RATE = struct.Struct("<I")  # mHz


def crc16(data: bytes) -> int:
    return binascii.crc_hqx(data, 0xFFFF)


def encode_frame(frame_type: int, payload: bytes = b"") -> bytes:
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes exceeds {MAX_PAYLOAD}")
    body = bytes((frame_type, len(payload))) + payload
    return SYNC + body + crc16(body).to_bytes(2, "little")


@dataclass(frozen=True)
class Frame:
    type: int
    payload: bytes


@dataclass(frozen=True)
class Decoded:
    frames: list[Frame]
    corrupt: int  # frames dropped for a bad CRC or an impossible length
    skipped: int  # bytes skipped while searching for a sync word
    rest: bytes  # an incomplete frame to prepend to the next bytes


def decode_frames(buffer: bytes) -> Decoded:
    frames, corrupt, skipped = [], 0, 0
    i, n = 0, len(buffer)
    while True:
        j = buffer.find(SYNC, i)
        if j < 0:
            keep = 1 if n > i and buffer[-1] == SYNC[0] else 0  # half a sync word at the end
            skipped += n - i - keep
            return Decoded(frames, corrupt, skipped, buffer[n - keep:])
        skipped += j - i
        if n - j < HEADER:
            return Decoded(frames, corrupt, skipped, buffer[j:])
        length = buffer[j + 3]
        if length > MAX_PAYLOAD:
            corrupt += 1
            i = j + 1
            continue
        end = j + HEADER + length + 2
        if end > n:
            return Decoded(frames, corrupt, skipped, buffer[j:])
        body = buffer[j + 2:end - 2]
        if crc16(body) != int.from_bytes(buffer[end - 2:end], "little"):
            corrupt += 1
            i = j + 1  # resynchronise: the true next frame may start inside this one
            continue
        frames.append(Frame(body[0], bytes(body[2:])))
        i = end


class FrameDecoder:
    """decode_frames over a byte stream that arrives in arbitrary chunks."""

    def __init__(self):
        self._rest = b""
        self.corrupt = 0
        self.skipped = 0

    def feed(self, data: bytes) -> list[Frame]:
        decoded = decode_frames(self._rest + data)
        self._rest = decoded.rest
        self.corrupt += decoded.corrupt
        self.skipped += decoded.skipped
        return decoded.frames


@dataclass(frozen=True)
class Sample:
    seq: int
    t_s: float  # device time
    counts: tuple[int, int, int]


@dataclass(frozen=True)
class Info:
    rate_hz: float
    lsb_nV: int
    model: str


def _unpack(layout: struct.Struct, payload: bytes, what: str):
    if len(payload) != layout.size:
        raise ProtocolError(f"{what} payload of {len(payload)} bytes, expected {layout.size}")
    return layout.unpack(payload)


def encode_sample(seq: int, t_s: float, counts) -> bytes:
    return encode_frame(SAMPLE, _SAMPLE.pack(seq % 2**32, round(t_s * 1e6), *(int(c) for c in counts)))


def parse_sample(payload: bytes) -> Sample:
    seq, t_us, x, y, z = _unpack(_SAMPLE, payload, "SAMPLE")
    return Sample(seq, t_us * 1e-6, (x, y, z))


def encode_info(rate_hz: float, lsb_nV: int, model: str) -> bytes:
    name = model.encode("ascii")[:MAX_PAYLOAD - _INFO.size]
    return encode_frame(INFO, _INFO.pack(round(rate_hz * 1000), lsb_nV) + name)


def parse_info(payload: bytes) -> Info:
    if len(payload) < _INFO.size:
        raise ProtocolError(f"INFO payload of {len(payload)} bytes, expected at least {_INFO.size}")
    rate_mHz, lsb = _INFO.unpack(payload[:_INFO.size])
    if rate_mHz == 0 or lsb == 0:
        raise ProtocolError("INFO: sample rate and LSB must be positive")
    try:
        model = payload[_INFO.size:].decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError("INFO: the model name is not ASCII") from None
    return Info(rate_mHz / 1000.0, lsb, model)


def encode_ack(command: int, status: int = ACK_OK) -> bytes:
    return encode_frame(ACK, _ACK.pack(command, status))


def parse_ack(payload: bytes) -> tuple[int, int]:
    return _unpack(_ACK, payload, "ACK")


def encode_set_rate(rate_hz: float) -> bytes:
    return encode_frame(SET_RATE, _RATE.pack(round(rate_hz * 1000)))


def parse_set_rate(payload: bytes) -> float:
    (rate_mHz,) = _unpack(_RATE, payload, "SET_RATE")
    if rate_mHz == 0:
        raise ProtocolError("SET_RATE: the rate must be positive")
    return rate_mHz / 1000.0
