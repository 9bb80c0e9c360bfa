"""ASCII lines framed `BODY*HH\\n`, HH the XOR of the body's bytes in two upper-case hex
digits (NMEA-style), as the serial stand and the serial inclinometer speak them; pure
functions on bytes. Anything that does not parse raises ProtocolError, never another
exception, so a reader can count a bad line and go on.
"""
from __future__ import annotations

import math
from functools import reduce

from .api import ProtocolError

MAX_LINE = 1024  # bytes, terminator included


def checksum(body: bytes) -> int:
    return reduce(lambda a, b: a ^ b, body, 0)


def frame_line(body: str) -> bytes:
    raw = body.encode("ascii")
    return raw + b"*%02X\n" % checksum(raw)


def unframe_line(line: bytes) -> str:
    """The body of one line (with or without its terminator); ProtocolError if malformed."""
    if len(line) > MAX_LINE:
        raise ProtocolError(f"line of {len(line)} bytes, longer than {MAX_LINE}")
    raw = line.rstrip(b"\r\n")
    body, star, digits = raw.rpartition(b"*")
    if not star or len(digits) != 2:
        raise ProtocolError(f"no '*HH' checksum at the end of {_show(raw)}")
    try:
        expected = int(digits.decode("ascii"), 16)
        text = body.decode("ascii")
    except (UnicodeDecodeError, ValueError):
        raise ProtocolError(f"not ASCII or bad checksum digits: {_show(raw)}") from None
    if checksum(body) != expected:
        raise ProtocolError(f"checksum {expected:02X} does not match {checksum(body):02X} in {_show(raw)}")
    if not text.isprintable():
        raise ProtocolError(f"control characters in {_show(raw)}")
    return text


def _show(raw: bytes) -> str:
    return repr(raw[:60]) + ("..." if len(raw) > 60 else "")


def parse_number(token: str, what: str) -> float:
    """A finite number from one token of a line; ProtocolError naming `what` otherwise."""
    try:
        value = float(token)
    except ValueError:
        raise ProtocolError(f"{what}: not a number: {token!r}") from None
    if not math.isfinite(value):
        raise ProtocolError(f"{what}: not finite: {token!r}")
    return value
