"""The inclinometer's line protocol (docs/protocols/level-serial.md): pure functions on bytes.

Lines are framed as the serial stand's (`BODY*HH\\n`, NMEA-style XOR checksum: plugins.line_framing).
"""
from __future__ import annotations

from dataclasses import dataclass

from triadcal.plugins.api import DeviceError, ProtocolError
from triadcal.plugins.line_framing import frame_line, parse_number, unframe_line

AXES = ("x", "y")


@dataclass(frozen=True)
class Tilt:
    x_deg: float
    y_deg: float
    temperature_c: float


def encode_query(command: str) -> bytes:
    return frame_line(command)


def parse_command(line: bytes) -> str:
    return unframe_line(line).strip()


def encode_tilt(tilt: Tilt) -> bytes:
    return frame_line(f"OK RD x={tilt.x_deg:+.5f} y={tilt.y_deg:+.5f} t={tilt.temperature_c:.1f}")


def encode_identity(model: str, serial: str, firmware: str) -> bytes:
    return frame_line(f"OK ID model={model} serial={serial} fw={firmware}")


def encode_error(command: str, code: str, text: str) -> bytes:
    return frame_line(f"ERR {command} {code} {text}")


def _fields(tokens: list[str], line: str) -> dict[str, str]:
    fields = {}
    for token in tokens:
        key, sep, value = token.partition("=")
        if not sep or not key:
            raise ProtocolError(f"inclinometer: field {token!r} is not key=value in {line!r}")
        fields[key] = value
    return fields


def parse_reply(line: bytes, command: str) -> dict[str, str]:
    """The fields of the reply to `command`; ProtocolError for a malformed line, DeviceError
    for the device's own error reply."""
    text = unframe_line(line)
    tokens = text.split(" ")
    if len(tokens) >= 3 and tokens[0] == "ERR" and tokens[1] == command:
        raise DeviceError(f"inclinometer: {command} refused: {tokens[2]} {' '.join(tokens[3:])}".rstrip())
    if len(tokens) < 2 or tokens[0] != "OK" or tokens[1] != command:
        raise ProtocolError(f"inclinometer: expected a reply to {command}, got {text!r}")
    return _fields(tokens[2:], text)


def parse_tilt(line: bytes) -> Tilt:
    fields = parse_reply(line, "RD")
    missing = [k for k in ("x", "y", "t") if k not in fields]
    if missing:
        raise ProtocolError(f"inclinometer: RD reply lacks {', '.join(missing)}")
    return Tilt(parse_number(fields["x"], "inclinometer x"), parse_number(fields["y"], "inclinometer y"),
                parse_number(fields["t"], "inclinometer t"))
