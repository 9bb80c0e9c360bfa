"""The example module's line protocol, as pure functions on bytes.

Every message is one ASCII line ending in "\\n", at most MAX_LINE bytes.

    host -> module   INFO | START | STOP
    module -> host   INFO <rate_hz> <model>     the answer to INFO
                     OK START | OK STOP         the answer to START and STOP
                     ERR <command> <reason>     a command it refuses
                     <seq>,<t_us>,<wx>,<wy>,<wz>
                                                one sample, between START and STOP: seq counts
                                                0..65535 and wraps, t_us is the module's clock
                                                in us since power-on, wx wy wz are the three
                                                channels in ADC counts

The parsers raise ProtocolError, and only that, with a message naming the line and what
is wrong with it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from triadcal.plugins.api import ProtocolError

MAX_LINE = 64
SEQ_MODULUS = 2**16
SAMPLE_FIELDS = ("seq", "t_us", "wx", "wy", "wz")
COMMANDS = ("INFO", "START", "STOP")


@dataclass(frozen=True)
class Sample:
    seq: int
    t_s: float  # the module's clock
    counts: tuple[int, int, int]


@dataclass(frozen=True)
class Reply:
    command: str  # the command it answers
    ok: bool
    text: str = ""  # INFO's fields, or ERR's reason


@dataclass(frozen=True)
class Info:
    rate_hz: float
    model: str


def encode_command(name: str) -> bytes:
    return f"{name}\n".encode("ascii")


def encode_sample(seq: int, t_s: float, counts) -> bytes:
    wx, wy, wz = (int(c) for c in counts)
    return f"{seq % SEQ_MODULUS},{round(t_s * 1e6)},{wx},{wy},{wz}\n".encode("ascii")


def encode_info(rate_hz: float, model: str) -> bytes:
    return f"INFO {float(rate_hz)} {model}\n".encode("ascii")


def encode_ok(command: str) -> bytes:
    return f"OK {command}\n".encode("ascii")


def encode_err(command: str, reason: str) -> bytes:
    return f"ERR {command} {reason}\n".encode("ascii")


def split_lines(pending: bytes, data: bytes) -> tuple[list[bytes], bytes]:
    """The complete lines in pending + data (without their "\\n"), and the incomplete rest."""
    *lines, rest = (pending + data).split(b"\n")
    if len(rest) > MAX_LINE:
        raise ProtocolError(f"{len(rest)} bytes without an end of line (a line has at most {MAX_LINE})")
    return lines, rest


def parse_line(line: bytes) -> Sample | Reply:
    """One line from the module, without its "\\n"."""
    try:
        text = line.decode("ascii").rstrip("\r")
    except UnicodeDecodeError:
        raise ProtocolError(f"line {line!r} is not ASCII") from None
    if text[:1].isdigit():
        return _parse_sample(text)
    word, _, rest = text.partition(" ")
    if word == "INFO" and rest:
        return Reply("INFO", True, rest)
    if word == "OK" and rest in COMMANDS:
        return Reply(rest, True)
    if word == "ERR" and rest:
        command, _, reason = rest.partition(" ")
        return Reply(command, False, reason)
    raise ProtocolError(f"line {text!r} is neither a sample nor a reply")


def _parse_sample(text: str) -> Sample:
    fields = text.split(",")
    if len(fields) != len(SAMPLE_FIELDS):
        raise ProtocolError(f"sample line {text!r} has {len(fields)} fields, expected {len(SAMPLE_FIELDS)} "
                            f"({','.join(SAMPLE_FIELDS)})")
    values = []
    for name, field in zip(SAMPLE_FIELDS, fields):
        try:
            values.append(int(field))
        except ValueError:
            raise ProtocolError(f"sample line {text!r}: {name} {field!r} is not an integer") from None
    seq, t_us, wx, wy, wz = values
    if not 0 <= seq < SEQ_MODULUS:
        raise ProtocolError(f"sample line {text!r}: seq {seq} is outside 0..{SEQ_MODULUS - 1}")
    if t_us < 0:
        raise ProtocolError(f"sample line {text!r}: t_us {t_us} is negative")
    return Sample(seq, t_us * 1e-6, (wx, wy, wz))


def parse_info(text: str) -> Info:
    """INFO's fields: the sample rate and the model."""
    rate, _, model = text.partition(" ")
    try:
        rate_hz = float(rate)
    except ValueError:
        raise ProtocolError(f"INFO {text!r}: the sample rate {rate!r} is not a number") from None
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ProtocolError(f"INFO {text!r}: the sample rate must be a positive number")
    return Info(rate_hz, model)
