"""The configurable stream's decoders and encoders (docs/protocols/stream.md), pure functions on bytes.

A board either prints one text line per sample (delimiter-separated fields, or a regular
expression with named groups) or sends fixed binary frames: optional sync bytes, a
`struct` layout, an optional checksum. Its settings name the fields: `t` (the board's
time), `seq` (a sample counter), `wx`, `wy`, `wz` (the three outputs, raw), optionally
`temp` (the board's temperature, deg C) and `gx`, `gy`, `gz` (an IMU's gyro, raw: all three
or none), and `_` (a field to skip). A `3s` field of a binary layout is a packed integer: a big-endian 24-bit
word holding a signed value of `packed_bits` bits, left-justified (the ADXL355's 20 bits).

`parse_line` raises ProtocolError, and only that; `FrameDecoder.feed` never raises: it
counts what does not decode as garbage and resynchronises.
"""
from __future__ import annotations

import binascii
import math
import re
import struct
from dataclasses import dataclass

from triadcal.plugins.api import ProtocolError, SettingsError

FORMATS = ("csv", "regex", "binary")
FIELDS = ("t", "seq", "wx", "wy", "wz", "temp", "gx", "gy", "gz")
OUTPUTS = ("wx", "wy", "wz")
GYRO = ("gx", "gy", "gz")
SKIP = "_"
CHECKSUMS = ("none", "crc16-ccitt", "crc8", "sum8")
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
MAX_LINE = 512  # longer than any sample line: bytes without a line end are garbage
PACKED = "3s"


def crc16_ccitt(data: bytes) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF."""
    return binascii.crc_hqx(data, 0xFFFF)


def crc8(data: bytes) -> int:
    """CRC-8/SMBUS: poly 0x07, init 0."""
    crc = 0
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc


CHECKSUM_FUNCTIONS = {"crc16-ccitt": (crc16_ccitt, 2), "crc8": (crc8, 1), "sum8": (lambda d: sum(d) & 0xFF, 1)}


@dataclass(frozen=True)
class Sample:
    """One decoded sample: the board's time in s (None if it sends none), its counter, raw outputs,
    and where its layout names them, its temperature in deg C and its raw gyro."""

    t_s: float | None
    seq: int | None
    raw: tuple[float, float, float]
    temp_C: float | None = None
    gyro: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class StreamFormat:
    """How one board's stream looks, from the stream module's settings."""

    kind: str
    fields: tuple[str, ...]
    delimiter: str = ","
    pattern: re.Pattern[bytes] | None = None
    layout: struct.Struct | None = None
    sync: bytes = b""
    checksum: str = "none"
    packed_bits: int = 0
    time_scale: float = 1.0

    @classmethod
    def from_settings(cls, settings: dict) -> StreamFormat:
        """The format the settings describe; a SettingsError naming the setting that does not fit."""
        kind = settings["format"]
        time_scale = TIME_UNITS[settings["time_unit"]]
        if kind == "regex":
            try:
                pattern = re.compile(settings["pattern"].encode())
            except re.error as exc:
                raise SettingsError(f"setting 'pattern': not a regular expression ({exc})") from None
            fields = tuple(name for name in pattern.groupindex if name in FIELDS)
            _check_fields(fields, "pattern", "named groups")
            return cls(kind, fields, pattern=pattern, time_scale=time_scale)
        fields = tuple(f.strip() for f in settings["fields"].split(","))
        unknown = [f for f in fields if f not in FIELDS and f != SKIP]
        if unknown:
            raise SettingsError(f"setting 'fields': {', '.join(unknown)} unknown; "
                                f"name each field one of {', '.join(FIELDS)} or {SKIP}")
        _check_fields(tuple(f for f in fields if f != SKIP), "fields", "fields")
        if kind == "csv":
            if not settings["delimiter"]:
                raise SettingsError("setting 'delimiter': empty; a csv stream needs one (',', ';', a space, \\t)")
            return cls(kind, fields, delimiter=settings["delimiter"].replace("\\t", "\t"), time_scale=time_scale)
        return cls(kind, fields, layout=_layout(settings["frame"], fields, settings["packed_bits"]),
                   sync=_sync_bytes(settings["sync"]), checksum=settings["checksum"],
                   packed_bits=settings["packed_bits"], time_scale=time_scale)

    @property
    def frame_size(self) -> int:
        assert self.layout is not None
        return len(self.sync) + self.layout.size + self.checksum_size

    @property
    def checksum_size(self) -> int:
        return CHECKSUM_FUNCTIONS[self.checksum][1] if self.checksum != "none" else 0

    @property
    def byte_order(self) -> str:
        assert self.layout is not None
        return "big" if self.layout.format[:1] in (">", "!") else "little"


def _check_fields(fields: tuple[str, ...], setting: str, what: str) -> None:
    missing = [f for f in OUTPUTS if f not in fields]
    twice = sorted({f for f in fields if fields.count(f) > 1})
    if missing or twice:
        problem = f"no {', '.join(missing)}" if missing else f"{', '.join(twice)} twice"
        raise SettingsError(f"setting '{setting}': {problem}; its {what} must name wx, wy and wz once each "
                            f"(and t, seq, temp, gx, gy, gz if the board sends them)")
    gyro = [f for f in GYRO if f in fields]
    if gyro and len(gyro) < len(GYRO):
        absent = ", ".join(f for f in GYRO if f not in gyro)
        raise SettingsError(f"setting '{setting}': {', '.join(gyro)} without {absent}; its {what} name the "
                            f"gyro's gx, gy and gz together, or none of them")


def _layout(frame: str, fields: tuple[str, ...], packed_bits: int) -> struct.Struct:
    try:
        layout = struct.Struct(frame)
    except struct.error as exc:
        raise SettingsError(f"setting 'frame' {frame!r}: not a struct format ({exc})") from None
    values = value_codes(frame)
    if len(values) != len(fields) or any(c.endswith(("s", "p")) and c != PACKED for c in values):
        raise SettingsError(f"setting 'frame' {frame!r}: {len(values)} values for the {len(fields)} fields "
                            f"{','.join(fields)}; one number (or a packed {PACKED}) per field")
    if PACKED in values and not 1 <= packed_bits <= 24:
        raise SettingsError(f"setting 'packed_bits': {packed_bits}; a frame with {PACKED} fields needs 1..24")
    return layout


def value_codes(frame: str) -> list[str]:
    """The struct codes of a layout's values, one per value: '<B3s2h' -> ['B', '3s', 'h', 'h']."""
    codes = []
    for count, code in re.findall(r"(\d*)([a-zA-Z?])", frame.lstrip("@=<>!")):
        if code in "sp":
            codes.append(f"{count}{code}")
        elif code != "x":
            codes.extend([code] * int(count or 1))
    return codes


def _sync_bytes(text: str) -> bytes:
    try:
        return bytes.fromhex(text)
    except ValueError:
        raise SettingsError(f"setting 'sync' {text!r}: not hex bytes (such as 'AA 55')") from None


def _sample(fmt: StreamFormat, values: dict[str, float]) -> Sample:
    t = values.get("t")
    seq = values.get("seq")
    gyro = (values["gx"], values["gy"], values["gz"]) if "gx" in values else None
    return Sample(None if t is None else t * fmt.time_scale, None if seq is None else int(seq),
                  (values["wx"], values["wy"], values["wz"]), values.get("temp"), gyro)


def parse_line(fmt: StreamFormat, line: bytes) -> Sample:
    """One text line (its line end stripped) as a sample; ProtocolError names the line and the problem."""
    text = line.rstrip(b"\r\n")
    shown = text[:60].decode("ascii", "replace")
    if fmt.pattern is not None:
        match = fmt.pattern.fullmatch(text)
        if match is None:
            raise ProtocolError(f"line {shown!r}: does not match the pattern")
        fields = {name: match.group(name) for name in fmt.fields}
    else:
        parts = text.decode("ascii", "replace").split(fmt.delimiter)
        if fmt.delimiter == " ":
            parts = [p for p in parts if p]  # aligned columns: runs of spaces are one delimiter
        if len(parts) != len(fmt.fields):
            raise ProtocolError(f"line {shown!r}: {len(parts)} fields, expected {len(fmt.fields)}")
        fields = {name: part for name, part in zip(fmt.fields, parts) if name != SKIP}
    values = {}
    for name, part in fields.items():
        try:
            value = float(part)
        except (TypeError, ValueError):
            raise ProtocolError(f"line {shown!r}: {name} {part!r} is not a number") from None
        if not math.isfinite(value):
            raise ProtocolError(f"line {shown!r}: {name} is not finite")
        values[name] = value
    return _sample(fmt, values)


def encode_line(fmt: StreamFormat, sample: Sample) -> bytes:
    """The csv line a board prints for this sample (the emulator's and the tests')."""
    values = _field_values(fmt, sample)
    return (fmt.delimiter.join("0" if name == SKIP else repr(values[name]) for name in fmt.fields) + "\n").encode()


def _field_values(fmt: StreamFormat, sample: Sample) -> dict[str, float]:
    values: dict[str, float] = dict(zip(OUTPUTS, sample.raw))
    if sample.t_s is not None:
        values["t"] = sample.t_s / fmt.time_scale
    if sample.seq is not None:
        values["seq"] = sample.seq
    if sample.temp_C is not None:
        values["temp"] = sample.temp_C
    if sample.gyro is not None:
        values.update(zip(GYRO, sample.gyro))
    return values


def _unpack_packed(word: bytes, bits: int) -> int:
    return int.from_bytes(word, "big", signed=True) >> (24 - bits)


def encode_frame(fmt: StreamFormat, sample: Sample) -> bytes:
    """The binary frame a board sends for this sample; raw values must fit their fields."""
    assert fmt.layout is not None
    values = _field_values(fmt, sample)
    packed: list[object] = []
    for name, code in zip(fmt.fields, value_codes(fmt.layout.format)):
        value = values.get(name, 0)
        if code == PACKED:
            packed.append((round(value) << (24 - fmt.packed_bits)).to_bytes(3, "big", signed=True))
        else:
            packed.append(value if code in "efd" else round(value))
    payload = fmt.layout.pack(*packed)
    return fmt.sync + payload + _checksum(fmt, payload)


def _checksum(fmt: StreamFormat, payload: bytes) -> bytes:
    if fmt.checksum == "none":
        return b""
    function, size = CHECKSUM_FUNCTIONS[fmt.checksum]
    return function(payload).to_bytes(size, fmt.byte_order)


class FrameDecoder:
    """Binary frames from a byte stream in any chunks. A frame whose checksum (or value) is
    wrong is garbage: with sync bytes the decoder looks for the next sync, with a checksum
    alone it slides one byte at a time until frames check again; `garbage` counts them
    (a run of misaligned bytes once)."""

    def __init__(self, fmt: StreamFormat):
        assert fmt.layout is not None
        self.fmt = fmt
        self.garbage = 0
        self._buffer = bytearray()
        self._sliding = False
        self._packed = [i for i, code in enumerate(value_codes(fmt.layout.format)) if code == PACKED]

    def feed(self, data: bytes) -> list[Sample]:
        self._buffer += data
        samples, fmt, size = [], self.fmt, self.fmt.frame_size
        while True:
            if fmt.sync:
                start = self._buffer.find(fmt.sync)
                if start < 0:
                    keep = len(fmt.sync) - 1  # a sync split across two chunks
                    if len(self._buffer) > keep:
                        self._mark_garbage()
                        del self._buffer[:len(self._buffer) - keep]
                    break
                if start:
                    self._mark_garbage()
                    del self._buffer[:start]
            if len(self._buffer) < size:
                break
            frame = bytes(self._buffer[:size])
            sample = self._decode(frame)
            if sample is None:
                if fmt.sync:
                    self.garbage += 1
                    self._sliding = True  # the bytes up to the next sync belong to this bad frame
                    del self._buffer[:len(fmt.sync)]
                else:
                    self._mark_garbage()
                    del self._buffer[:1 if fmt.checksum != "none" else size]
                continue
            self._sliding = False
            del self._buffer[:size]
            samples.append(sample)
        return samples

    def _mark_garbage(self) -> None:
        if not self._sliding:
            self.garbage += 1
            self._sliding = True

    def _decode(self, frame: bytes) -> Sample | None:
        fmt = self.fmt
        assert fmt.layout is not None
        payload = frame[len(fmt.sync):len(fmt.sync) + fmt.layout.size]
        if fmt.checksum != "none" and frame[len(fmt.sync) + fmt.layout.size:] != _checksum(fmt, payload):
            return None
        unpacked = list(fmt.layout.unpack(payload))
        for i in self._packed:
            unpacked[i] = _unpack_packed(unpacked[i], fmt.packed_bits)
        values = {name: float(v) for name, v in zip(fmt.fields, unpacked) if name != SKIP}
        if not all(math.isfinite(v) for v in values.values()):
            return None  # a float field with a NaN: noise on the line
        return _sample(fmt, values)
