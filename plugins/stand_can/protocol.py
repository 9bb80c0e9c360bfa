"""The CAN stand's frame layout (docs/protocols/stand-can.md), as pure functions.

Classic CAN, 11-bit identifiers, every frame 8 data bytes, little-endian. Identifiers are
a function code plus the stand's node id (1..127), CANopen style. Frames are plain
(arbitration id, data) pairs here, so this module needs no python-can; `decode` raises
ProtocolError and only that for anything that is not a valid frame of this stand.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan, Trajectory
from triadcal.plugins.api import ProtocolError, StandLimits, StandState

# Function codes (identifier = code + node).
EMCY = 0x080  # stand -> host: a fault occurred
TLM_L1 = 0x180  # stand -> host: lambda1 reading, sequence, state
TLM_L2 = 0x280  # stand -> host: lambda2 reading, same sequence
CMD = 0x200  # host -> stand: a command
CMD_REPLY = 0x300  # stand -> host: its result
PARAM = 0x600  # host -> stand: write or read a parameter
PARAM_REPLY = 0x580  # stand -> host: its result
HEARTBEAT = 0x700  # stand -> host: state and fault, 10 Hz

ANGLE_LSB_DEG = 1e-5  # telemetry angles, i32 (+-21474 deg)
PARAM_ANGLE_LSB_DEG = 1e-6  # angle parameters, i32 (+-2147 deg)
PARAM_TIME_LSB_S = 1e-6  # time parameters, i32 (up to 2147 s)

# Commands.
OP_MOVE = 0x01  # to the targets of parameter 0x01
OP_RUN_HARMONIC = 0x02  # parameters 0x10
OP_RUN_PLAN = 0x03  # parameters 0x20, 0x21
OP_STOP = 0x04
OP_STREAM = 0x05  # argument: telemetry rate in Hz, 0 stops; the reply carries the device time of sample 0
OP_CLEAR_FAULT = 0x06
OPS = {OP_MOVE: "MOVE", OP_RUN_HARMONIC: "RUN_HARMONIC", OP_RUN_PLAN: "RUN_PLAN", OP_STOP: "STOP",
       OP_STREAM: "STREAM", OP_CLEAR_FAULT: "CLEAR_FAULT"}

# Parameters (index, sub).
P_TARGET = 0x01  # sub 0, 1: lambda1, lambda2 (angle)
P_HARMONIC = 0x10  # sub 0..6: A1, T1, A2, T2, still, oscillation, ramp
P_PLAN = 0x20  # sub 0 dwell, 1 move (time), 2 number of positions
P_PLAN_POSITION = 0x21  # sub 2k, 2k+1: lambda1, lambda2 of position k (angle)
P_LIMITS = 0x40  # read only; sub 0 rate (udeg/s), 1 acc (udeg/s^2), 2..5 lambda1 lo, hi, lambda2 lo, hi, 6 flags
P_IDENTITY = 0x41  # read only; sub 0 model code, 1 firmware (major*100+minor), 2 serial number
HARMONIC_SUBS = ("A1", "T1", "A2", "T2", "still", "oscillation", "ramp")
MAX_PLAN_POSITIONS = 127

# Status codes of CMD_REPLY and PARAM_REPLY.
ST_OK = 0x00
STATUS_TEXT = {
    0x00: "ok",
    0x01: "unknown command or parameter",
    0x02: "bad value",
    0x03: "read-only parameter",
    0x10: "target outside the angle range",
    0x11: "peak rate above the limit",
    0x12: "peak acceleration above the limit",
    0x20: "fault active: clear it first",
    0x21: "trajectory parameters incomplete",
}
LIMIT_STATUS = (0x10, 0x11, 0x12)

# Fault codes (EMCY, heartbeat, TLM_L1).
FAULT_TEXT = {0x01: "drive fault", 0x02: "following error", 0x03: "angle encoder error", 0x04: "emergency stop pressed"}

STATE_CODES = {StandState.IDLE: 0, StandState.MOVING: 1, StandState.RUNNING: 2, StandState.FAULT: 3}
STATES_BY_CODE = {v: k for k, v in STATE_CODES.items()}

_I32 = 2**31


@dataclass(frozen=True)
class CanFrame:
    arbitration_id: int
    data: bytes


@dataclass(frozen=True)
class AngleHalf:
    """One of the two telemetry frames of a sample."""
    axis: int  # 0 or 1
    seq: int
    angle_deg: float
    state: StandState | None  # TLM_L1 only
    fault: int  # TLM_L1 only


@dataclass(frozen=True)
class Command:
    op: int
    arg: int


@dataclass(frozen=True)
class CommandReply:
    op: int
    status: int
    t0_s: float


@dataclass(frozen=True)
class Param:
    index: int
    sub: int
    read: bool
    value: int


@dataclass(frozen=True)
class ParamReply:
    index: int
    sub: int
    status: int
    value: int


@dataclass(frozen=True)
class Heartbeat:
    state: StandState
    fault: int


@dataclass(frozen=True)
class Emergency:
    fault: int


def check_node(node: int) -> int:
    if not 1 <= node <= 127:
        raise ValueError(f"CAN node id must be 1..127, got {node}")
    return node


def _frame(code: int, node: int, layout: str, *values) -> CanFrame:
    return CanFrame(code + node, struct.pack(layout, *values))


def encode_angle(node: int, axis: int, seq: int, angle_deg: float, state: StandState = StandState.IDLE,
                 fault: int = 0) -> CanFrame:
    value = _i32(angle_deg / ANGLE_LSB_DEG, f"lambda{axis + 1}")
    if axis == 0:
        return _frame(TLM_L1, node, "<iHBB", value, seq % 2**16, STATE_CODES[state], fault)
    return _frame(TLM_L2, node, "<iHxx", value, seq % 2**16)


def encode_command(node: int, op: int, arg: int = 0) -> CanFrame:
    return _frame(CMD, node, "<BxHxxxx", op, arg)


def encode_command_reply(node: int, op: int, status: int, t0_s: float = 0.0) -> CanFrame:
    t_us = round(t0_s * 1e6) % 2**48
    return _frame(CMD_REPLY, node, "<BBIH", op, status, t_us & 0xFFFFFFFF, t_us >> 32)


def encode_param(node: int, index: int, sub: int, value: int = 0, read: bool = False) -> CanFrame:
    return _frame(PARAM, node, "<BBBxi", index, sub, int(read), value)


def encode_param_reply(node: int, index: int, sub: int, status: int, value: int = 0) -> CanFrame:
    return _frame(PARAM_REPLY, node, "<BBBxi", index, sub, status, value)


def encode_heartbeat(node: int, state: StandState, fault: int = 0) -> CanFrame:
    return _frame(HEARTBEAT, node, "<BBxxxxxx", STATE_CODES[state], fault)


def encode_emergency(node: int, fault: int) -> CanFrame:
    return _frame(EMCY, node, "<Bxxxxxxx", fault)


def _i32(value: float, what: str) -> int:
    v = int(round(value))
    if not -_I32 <= v < _I32:
        raise ProtocolError(f"{what} = {value:g} LSB does not fit its 32-bit field")
    return v


def function_code(node: int, arbitration_id: int) -> int | None:
    """The function code of a frame of node `node`, or None for another node's frame."""
    code = arbitration_id - node
    return code if code in _LAYOUTS else None


def decode(node: int, frame: CanFrame):
    """The typed message of one frame of node `node`; ProtocolError if it is none."""
    code = frame.arbitration_id - node
    data = bytes(frame.data)
    if code not in _LAYOUTS:
        raise ProtocolError(f"identifier 0x{frame.arbitration_id:03X} is not a frame of node {node}")
    if len(data) != 8:
        raise ProtocolError(f"frame 0x{frame.arbitration_id:03X} has {len(data)} data bytes, expected 8")
    layout, build = _LAYOUTS[code]
    return build(*struct.unpack(layout, data))


def _state(code: int) -> StandState:
    if code not in STATES_BY_CODE:
        raise ProtocolError(f"state code {code} is not one of {sorted(STATES_BY_CODE)}")
    return STATES_BY_CODE[code]


_LAYOUTS = {
    TLM_L1: ("<iHBB", lambda v, seq, st, fault: AngleHalf(0, seq, v * ANGLE_LSB_DEG, _state(st), fault)),
    TLM_L2: ("<iHxx", lambda v, seq: AngleHalf(1, seq, v * ANGLE_LSB_DEG, None, 0)),
    CMD: ("<BxHxxxx", Command),
    CMD_REPLY: ("<BBIH", lambda op, st, lo, hi: CommandReply(op, st, (lo | hi << 32) * 1e-6)),
    PARAM: ("<BBBxi", lambda i, s, rw, v: Param(i, s, bool(rw), v)),
    PARAM_REPLY: ("<BBBxi", ParamReply),
    HEARTBEAT: ("<BBxxxxxx", lambda st, fault: Heartbeat(_state(st), fault)),
    EMCY: ("<Bxxxxxxx", Emergency),
}


# --- trajectories as parameters ----------------------------------------------------------

def angle_param(rad: float, what: str) -> int:
    return _i32(np.degrees(rad) / PARAM_ANGLE_LSB_DEG, what)


def time_param(s: float, what: str) -> int:
    return _i32(s / PARAM_TIME_LSB_S, what)


def trajectory_params(trajectory: Trajectory) -> tuple[int, list[tuple[int, int, int]]]:
    """The (index, sub, value) writes that load this trajectory, and the op that runs it."""
    if isinstance(trajectory, HarmonicLaw):
        p = trajectory
        values = (angle_param(p.A1_rad, "A1"), time_param(p.T1_s, "T1"), angle_param(p.A2_rad, "A2"),
                  time_param(p.T2_s, "T2"), time_param(p.still_s, "still"), time_param(p.oscillation_s, "oscillation"),
                  time_param(p.ramp_s, "ramp"))
        return OP_RUN_HARMONIC, [(P_HARMONIC, sub, v) for sub, v in enumerate(values)]
    if isinstance(trajectory, StaticPlan):
        n = len(trajectory.positions_rad)
        if n > MAX_PLAN_POSITIONS:
            raise ProtocolError(f"the CAN stand takes plans of at most {MAX_PLAN_POSITIONS} positions, not {n}")
        writes = [(P_PLAN, 0, time_param(trajectory.dwell_s, "dwell")),
                  (P_PLAN, 1, time_param(trajectory.move_s, "move")),
                  (P_PLAN, 2, n)]
        for k, (a, b) in enumerate(trajectory.positions_rad):
            writes += [(P_PLAN_POSITION, 2 * k, angle_param(a, f"position {k + 1}")),
                       (P_PLAN_POSITION, 2 * k + 1, angle_param(b, f"position {k + 1}"))]
        return OP_RUN_PLAN, writes
    raise ProtocolError(f"the CAN stand runs a HarmonicLaw or a StaticPlan, not a {type(trajectory).__name__}")


def trajectory_from_params(op: int, params: dict) -> HarmonicLaw | StaticPlan:
    """The trajectory an op runs, from the stand's parameter table {(index, sub): value}."""
    def get(index, sub):
        if (index, sub) not in params:
            raise ProtocolError(f"parameter 0x{index:02X}.{sub} not set")
        return params[(index, sub)]

    def angle(index, sub):
        return np.radians(get(index, sub) * PARAM_ANGLE_LSB_DEG)

    def time(index, sub):
        return get(index, sub) * PARAM_TIME_LSB_S

    if op == OP_RUN_HARMONIC:
        a1, t1, a2, t2 = angle(P_HARMONIC, 0), time(P_HARMONIC, 1), angle(P_HARMONIC, 2), time(P_HARMONIC, 3)
        still, osc, ramp = (time(P_HARMONIC, s) for s in (4, 5, 6))
        if min(t1, t2) <= 0 or min(still, osc, ramp) < 0:
            raise ProtocolError("harmonic periods must be positive, still, oscillation and ramp not negative")
        return HarmonicLaw(a1, t1, a2, t2, still, osc, ramp)
    if op == OP_RUN_PLAN:
        n = get(P_PLAN, 2)
        if not 1 <= n <= MAX_PLAN_POSITIONS or time(P_PLAN, 0) < 0 or time(P_PLAN, 1) <= 0:
            raise ProtocolError("plan needs 1..127 positions, a dwell not negative and a positive move time")
        positions = tuple((angle(P_PLAN_POSITION, 2 * k), angle(P_PLAN_POSITION, 2 * k + 1)) for k in range(n))
        return StaticPlan(positions, time(P_PLAN, 0), time(P_PLAN, 1))
    raise ProtocolError(f"op 0x{op:02X} runs no trajectory")


# --- limits as parameters --------------------------------------------------------

UNLIMITED_L1, UNLIMITED_L2 = 1, 2  # P_LIMITS sub 6 flags


def limits_params(limits: StandLimits) -> dict:
    """{sub: value} of parameter P_LIMITS."""
    out = {0: _i32(np.degrees(limits.peak_rate_rad_s) * 1e6, "peak rate"),
           1: _i32(np.degrees(limits.peak_acc_rad_s2) * 1e6, "peak acceleration"), 6: 0}
    for axis, span in enumerate((limits.lambda1_range_rad, limits.lambda2_range_rad)):
        if span is None:
            out[6] |= (UNLIMITED_L1, UNLIMITED_L2)[axis]
            span = (0.0, 0.0)
        out[2 + 2 * axis], out[3 + 2 * axis] = angle_param(span[0], "range"), angle_param(span[1], "range")
    return out


def limits_from_params(values: dict) -> StandLimits:
    rate, acc = values[0] * 1e-6, values[1] * 1e-6
    if rate <= 0 or acc <= 0:
        raise ProtocolError("the stand reports a peak rate or acceleration that is not positive")
    spans = []
    for axis in range(2):
        if values[6] & (UNLIMITED_L1, UNLIMITED_L2)[axis]:
            spans.append(None)
        else:
            lo, hi = (np.radians(values[s] * PARAM_ANGLE_LSB_DEG) for s in (2 + 2 * axis, 3 + 2 * axis))
            if lo >= hi:
                raise ProtocolError(f"the stand reports an empty lambda{axis + 1} range")
            spans.append((float(lo), float(hi)))
    return StandLimits(float(np.radians(rate)), float(np.radians(acc)), spans[0], spans[1])
