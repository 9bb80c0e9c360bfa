"""The serial stand's ASCII line protocol (docs/protocols/stand-serial.md), as pure functions on bytes.

Every line, in both directions, is framed `BODY*HH\\n` (plugins.line_framing). Anything that
does not parse raises ProtocolError, never another exception, so a reader can count a bad
line and go on.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan, Trajectory
from triadcal.plugins.api import ProtocolError, StandLimits, StandState
from triadcal.plugins.line_framing import frame_line, parse_number, unframe_line

MAX_SEQ = 2**32

STATE_CODES = {StandState.IDLE: "I", StandState.MOVING: "M", StandState.RUNNING: "R", StandState.FAULT: "F"}
STATES_BY_CODE = {v: k for k, v in STATE_CODES.items()}
STATE_NAMES = {s.value: s for s in StandState}

# Refusals (ERR replies). E10..E12 are the out-of-limit ones; the driver raises LimitError for them.
ERROR_CODES = {
    "E01": "unknown command",
    "E02": "bad arguments",
    "E03": "bad checksum",
    "E04": "line too long",
    "E10": "target outside the angle range",
    "E11": "peak rate above the limit",
    "E12": "peak acceleration above the limit",
    "E20": "fault active: send CLEAR first",
}
LIMIT_ERRORS = ("E10", "E11", "E12")

# Drive faults (F lines and the STATUS field `fault`).
FAULT_CODES = {
    "F01": "drive fault",
    "F02": "following error",
    "F03": "angle encoder error",
    "F04": "emergency stop pressed",
}


@dataclass(frozen=True)
class Telemetry:
    seq: int
    t_s: float  # device time
    angles_deg: tuple[float, float]
    state: StandState


@dataclass(frozen=True)
class Reply:
    command: str
    ok: bool
    fields: dict
    code: str = ""
    message: str = ""


@dataclass(frozen=True)
class FaultReport:
    code: str
    message: str


def _num(x: float) -> str:
    return f"{x:.10g}"


def _int(token: str, what: str, upper: int) -> int:
    if not token.isdigit() or not token.isascii():
        raise ProtocolError(f"{what}: not an unsigned integer: {token!r}")
    value = int(token)
    if value >= upper:
        raise ProtocolError(f"{what}: {value} is out of range")
    return value


# --- host -> stand ---------------------------------------------------------------

def encode_command(name: str, *args) -> bytes:
    return frame_line(" ".join([name, *(a if isinstance(a, str) else _num(a) for a in args)]))


def parse_command(line: bytes) -> tuple[str, list[str]]:
    tokens = unframe_line(line).split()
    if not tokens:
        raise ProtocolError("empty command")
    return tokens[0].upper(), tokens[1:]


def trajectory_command(trajectory: Trajectory) -> bytes:
    """HARM or PLAN command that makes the stand run this trajectory."""
    if isinstance(trajectory, HarmonicLaw):
        p = trajectory
        return encode_command("HARM", np.degrees(p.A1_rad), p.T1_s, np.degrees(p.A2_rad), p.T2_s,
                              p.still_s, p.ramp_s, p.oscillation_s)
    if isinstance(trajectory, StaticPlan):
        positions = [f"{_num(np.degrees(a))},{_num(np.degrees(b))}" for a, b in trajectory.positions_rad]
        return encode_command("PLAN", trajectory.dwell_s, trajectory.move_s, *positions)
    raise ProtocolError(f"the serial stand runs a HarmonicLaw or a StaticPlan, not a {type(trajectory).__name__}")


def parse_trajectory(name: str, args: list[str]) -> HarmonicLaw | StaticPlan:
    """The trajectory of a HARM or PLAN command's arguments (the inverse of trajectory_command)."""
    if name == "HARM":
        keys = ("A1_deg", "T1_s", "A2_deg", "T2_s", "still_s", "ramp_s", "duration_s")
        if len(args) != len(keys):
            raise ProtocolError(f"HARM takes {len(keys)} arguments ({' '.join(keys)}), got {len(args)}")
        a1, t1, a2, t2, still, ramp, duration = (parse_number(a, k) for a, k in zip(args, keys))
        if min(t1, t2) <= 0 or min(still, ramp, duration) < 0:
            raise ProtocolError("HARM: periods must be positive, still, ramp and duration not negative")
        return HarmonicLaw(np.radians(a1), t1, np.radians(a2), t2, still, duration, ramp)
    if name == "PLAN":
        if len(args) < 3:
            raise ProtocolError("PLAN takes dwell_s move_s and at least one position l1,l2")
        dwell, move = parse_number(args[0], "dwell_s"), parse_number(args[1], "move_s")
        if dwell < 0 or move <= 0:
            raise ProtocolError("PLAN: dwell_s must not be negative and move_s must be positive")
        positions = []
        for k, token in enumerate(args[2:]):
            parts = token.split(",")
            if len(parts) != 2:
                raise ProtocolError(f"PLAN position {k + 1}: expected l1,l2 in deg, got {token!r}")
            positions.append(tuple(np.radians(parse_number(p, f"PLAN position {k + 1}")) for p in parts))
        return StaticPlan(tuple(positions), dwell, move)
    raise ProtocolError(f"{name} is not a trajectory command")


# --- stand -> host ---------------------------------------------------------------

def encode_telemetry(seq: int, t_s: float, l1_deg: float, l2_deg: float, state: StandState) -> bytes:
    return frame_line(f"A {seq % MAX_SEQ} {round(t_s * 1e6)} {l1_deg:.6f} {l2_deg:.6f} {STATE_CODES[state]}")


def encode_ok(command: str, **fields) -> bytes:
    return frame_line(" ".join(["OK", command, *(f"{k}={_field(v)}" for k, v in fields.items())]))


def encode_err(command: str, code: str, message: str) -> bytes:
    return frame_line(f"ERR {command} {code} {_clean(message)}")


def encode_fault(code: str, message: str) -> bytes:
    return frame_line(f"F {code} {_clean(message)}")


def _field(value) -> str:
    return _num(value) if isinstance(value, float) else str(value)


def _clean(message: str) -> str:
    """A message that fits in a line: ASCII, printable, no '*'."""
    text = message.encode("ascii", "replace").decode("ascii").replace("*", "x")
    return "".join(c for c in text if c.isprintable())[:200]


def parse_stand_line(line: bytes) -> Telemetry | Reply | FaultReport:
    tokens = unframe_line(line).split(" ")
    kind = tokens[0]
    if kind == "A":
        if len(tokens) != 6:
            raise ProtocolError(f"telemetry has {len(tokens)} fields, expected 6")
        seq = _int(tokens[1], "telemetry seq", MAX_SEQ)
        t_us = _int(tokens[2], "telemetry time", 2**63)
        angles = (parse_number(tokens[3], "lambda1"), parse_number(tokens[4], "lambda2"))
        if tokens[5] not in STATES_BY_CODE:
            raise ProtocolError(f"telemetry state {tokens[5]!r} is not one of {''.join(STATES_BY_CODE)}")
        return Telemetry(seq, t_us * 1e-6, angles, STATES_BY_CODE[tokens[5]])
    if kind == "OK" and len(tokens) >= 2:
        fields = {}
        for token in tokens[2:]:
            key, eq, value = token.partition("=")
            if not eq or not key:
                raise ProtocolError(f"reply field {token!r} is not key=value")
            fields[key] = value
        return Reply(tokens[1], True, fields)
    if kind == "ERR" and len(tokens) >= 3:
        return Reply(tokens[1], False, {}, tokens[2], " ".join(tokens[3:]))
    if kind == "F" and len(tokens) >= 2:
        return FaultReport(tokens[1], " ".join(tokens[2:]))
    raise ProtocolError(f"unknown line kind {kind!r}")


# --- reply fields ------------------------------------------------------------------

def limits_fields(limits: StandLimits) -> dict:
    def span(r):
        return "free" if r is None else f"{_num(np.degrees(r[0]))},{_num(np.degrees(r[1]))}"
    return {"rate": float(np.degrees(limits.peak_rate_rad_s)), "acc": float(np.degrees(limits.peak_acc_rad_s2)),
            "l1": span(limits.lambda1_range_rad), "l2": span(limits.lambda2_range_rad)}


def parse_limits(fields: dict) -> StandLimits:
    def span(key):
        text = _required(fields, key, "LIMITS")
        if text == "free":
            return None
        parts = text.split(",")
        if len(parts) != 2:
            raise ProtocolError(f"LIMITS {key}={text!r}: expected lo,hi in deg or 'free'")
        lo, hi = (np.radians(parse_number(p, f"LIMITS {key}")) for p in parts)
        if lo >= hi:
            raise ProtocolError(f"LIMITS {key}={text!r}: empty range")
        return float(lo), float(hi)
    rate = parse_number(_required(fields, "rate", "LIMITS"), "LIMITS rate")
    acc = parse_number(_required(fields, "acc", "LIMITS"), "LIMITS acc")
    if rate <= 0 or acc <= 0:
        raise ProtocolError("LIMITS: rate and acc must be positive")
    return StandLimits(float(np.radians(rate)), float(np.radians(acc)), span("l1"), span("l2"))


def status_fields(state: StandState, angles_deg, fault_code: str | None) -> dict:
    return {"state": state.value, "l1": f"{angles_deg[0]:.6f}", "l2": f"{angles_deg[1]:.6f}",
            "fault": fault_code or "none"}


def parse_status(fields: dict) -> tuple[StandState, tuple[float, float], str | None]:
    """(state, angles in deg, fault code or None) of a STATUS reply."""
    state = _required(fields, "state", "STATUS")
    if state not in STATE_NAMES:
        raise ProtocolError(f"STATUS state={state!r} is not one of {', '.join(STATE_NAMES)}")
    angles = (parse_number(_required(fields, "l1", "STATUS"), "STATUS l1"),
              parse_number(_required(fields, "l2", "STATUS"), "STATUS l2"))
    fault = _required(fields, "fault", "STATUS")
    return STATE_NAMES[state], angles, None if fault == "none" else fault


def _required(fields: dict, key: str, what: str) -> str:
    if key not in fields:
        raise ProtocolError(f"{what} reply lacks the field {key}")
    return fields[key]
