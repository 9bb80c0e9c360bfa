"""The CAN stand driver: the Stand API over the frame layout of protocol.py, on a python-can bus.

The bus is injected as a factory, called by open() (`plugins.can_bus.open_bus` builds one from
explicit interface and channel settings; tests pass python-can's virtual bus).
A reader thread receives every frame: telemetry pairs become angle readings, replies go
to the waiting command, heartbeats keep the stand's state, an emergency frame ends the
stream with the fault. Silence longer than the timeout, heartbeats included, is a
DeviceTimeout; CAN cannot tell an unplugged stand from a mute one.
"""
from __future__ import annotations

import logging
import threading
from collections.abc import Callable

import can
import numpy as np

from triadcal.estimator.trajectory import Trajectory
from triadcal.plugins.api import (
    AngleBlock,
    DeviceDisconnected,
    DeviceError,
    DeviceInfo,
    LimitError,
    MonotonicClock,
    ProtocolError,
    Stand,
    StandState,
    StandStatus,
)
from triadcal.plugins.wire import DeviceTimeSync, Replies, SequenceCounter, StreamBuffer

from . import protocol as p

log = logging.getLogger(__name__)

PLUGIN = "stand_can"  # the entry-point name, as DeviceInfo.plugin


class CanStand(Stand):
    def __init__(self, bus_factory: Callable[[], can.BusABC], *, node: int = 0x10, telemetry_hz: int = 100,
                 timeout_s: float = 1.0, time_sync: DeviceTimeSync | None = None, name: str = "stand-can"):
        self._bus_factory, self.bus, self.node = bus_factory, None, p.check_node(node)
        self.telemetry_hz, self.timeout_s, self.name = int(telemetry_hz), timeout_s, name
        self.info = DeviceInfo("stand", PLUGIN)
        self.limits = None  # read from the stand by open()
        self._time = time_sync or DeviceTimeSync(MonotonicClock())
        self._replies = Replies()
        self._command_lock = threading.Lock()
        self._seq = SequenceCounter(2**16)
        self._angles = StreamBuffer(2, name)
        self._half: p.AngleHalf | None = None  # lambda1 waiting for its lambda2
        self._t0 = 0.0
        self._state = StandState.IDLE
        self._fault = 0
        self._last_angles = (0.0, 0.0)
        self._running = threading.Event()
        self._thread: threading.Thread | None = None

    # --- Stand API ---

    def open(self) -> None:
        self.bus = self._bus_factory()
        self._running.set()
        self._thread = threading.Thread(target=self._receive, name=f"{self.name} reader", daemon=True)
        self._thread.start()
        try:
            model, firmware, serial_number = (self._read_param(p.P_IDENTITY, s) for s in range(3))
            self.info = DeviceInfo("stand", PLUGIN, f"model {model}", str(serial_number),
                                   f"{firmware // 100}.{firmware % 100}")
            self.limits = p.limits_from_params({s: self._read_param(p.P_LIMITS, s) for s in range(7)})
            self._command(p.OP_STREAM, self.telemetry_hz)
            self._angles.expect(True)
        except DeviceError:
            self.close()
            raise

    def close(self) -> None:
        if self._thread is None:
            return
        self._angles.end_before_close(lambda: self._command(p.OP_STREAM, 0), "the telemetry")
        self._angles.expect(False)
        self._running.clear()
        self._thread.join(timeout=2.0)
        self._thread = None
        self.bus.shutdown()

    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        if problems := self.limits.position_violations(lambda1_rad, lambda2_rad):
            raise LimitError("; ".join(problems))
        self._write_param(p.P_TARGET, 0, p.angle_param(lambda1_rad, "lambda1"))
        self._write_param(p.P_TARGET, 1, p.angle_param(lambda2_rad, "lambda2"))
        self._command(p.OP_MOVE)
        self._state = StandState.MOVING  # until a later heartbeat says otherwise

    def run_trajectory(self, trajectory: Trajectory) -> None:
        problems = self.limits.violations(trajectory)
        if problems:
            raise LimitError(f"{self.name}: the stand cannot run this trajectory: {'; '.join(problems)}")
        try:
            op, writes = p.trajectory_params(trajectory)
        except ProtocolError as exc:
            raise DeviceError(f"{self.name}: {exc}") from None
        for index, sub, value in writes:
            self._write_param(index, sub, value)
        self._command(op)
        self._state = StandState.RUNNING  # until a later heartbeat says otherwise

    def stop(self) -> None:
        """Commands the stop whatever the stream's state (also after a fault); raises the
        DeviceError that kept it from being confirmed, after logging it."""
        try:
            self._command(p.OP_STOP, check_stream=False)
        except DeviceError as exc:
            log.warning("%s: STOP not confirmed: %s", self.name, exc)
            raise

    def status(self) -> StandStatus:
        error = self._angles.error
        if isinstance(error, DeviceDisconnected):
            raise error
        fault = None if not self._fault else f"0x{self._fault:02X} {p.FAULT_TEXT.get(self._fault, 'unknown fault')}"
        return StandStatus(self._state, self._last_angles, fault)

    def read_angles(self) -> AngleBlock:
        taken = self._angles.take(self.timeout_s)
        return AngleBlock(taken.t, np.radians(taken.rows), taken.lost, taken.t_device, taken.t_received)

    def clear_fault(self) -> None:
        self._command(p.OP_CLEAR_FAULT, check_stream=False)
        self._angles.clear_error()

    # --- the bus ---

    def _send(self, frame: p.CanFrame) -> None:
        try:
            self.bus.send(can.Message(arbitration_id=frame.arbitration_id, data=frame.data, is_extended_id=False),
                          timeout=self.timeout_s)
        except can.CanError as exc:
            raise DeviceDisconnected(f"{self.name}: sending on the CAN bus failed ({exc})") from None

    def _exchange(self, frame: p.CanFrame, matches, what: str, check_stream: bool = True):
        if self._thread is None:
            raise DeviceDisconnected(f"{self.name}: not open")
        error = self._angles.error
        if error is not None and (check_stream or isinstance(error, DeviceDisconnected)):
            raise error
        with self._command_lock:
            self._send(frame)
            return self._replies.wait(matches, self.timeout_s, f"{self.name} {what} (node 0x{self.node:02X})")

    def _command(self, op: int, arg: int = 0, check_stream: bool = True) -> p.CommandReply:
        reply = self._exchange(p.encode_command(self.node, op, arg),
                               lambda r: isinstance(r, p.CommandReply) and r.op == op, p.OPS[op], check_stream)
        self._check(reply.status, p.OPS[op])
        return reply

    def _write_param(self, index: int, sub: int, value: int) -> None:
        reply = self._exchange(p.encode_param(self.node, index, sub, value), _param_reply(index, sub),
                               f"parameter 0x{index:02X}.{sub}")
        self._check(reply.status, f"parameter 0x{index:02X}.{sub} = {value}")

    def _read_param(self, index: int, sub: int) -> int:
        reply = self._exchange(p.encode_param(self.node, index, sub, read=True), _param_reply(index, sub),
                               f"reading parameter 0x{index:02X}.{sub}")
        self._check(reply.status, f"reading parameter 0x{index:02X}.{sub}")
        return reply.value

    def _check(self, status: int, what: str) -> None:
        if status != p.ST_OK:
            text = f"{self.name}: {what} refused: 0x{status:02X} {p.STATUS_TEXT.get(status, 'unknown status')}"
            raise (LimitError if status in p.LIMIT_STATUS else DeviceError)(text)

    def _receive(self) -> None:
        while self._running.is_set():
            try:
                message = self.bus.recv(timeout=0.02)
            except (can.CanError, OSError, ValueError) as exc:
                error = DeviceDisconnected(f"{self.name}: the CAN bus failed ({exc})")
                self._angles.fail(error)
                self._replies.put(error)
                return
            if message is None or message.is_extended_id or message.is_remote_frame:
                continue
            try:
                decoded = p.decode(self.node, p.CanFrame(message.arbitration_id, bytes(message.data)))
            except ProtocolError as exc:
                if p.function_code(self.node, message.arbitration_id) is not None:  # ours, but malformed
                    self._angles.fail(ProtocolError(f"{self.name}: malformed frame from the stand ({exc})"))
                continue  # another node's traffic
            self._dispatch(decoded)

    def _dispatch(self, message) -> None:
        if isinstance(message, (p.Command, p.Param)):
            return  # our own requests, echoed by some interfaces
        self._angles.touch()
        if isinstance(message, p.AngleHalf):
            self._on_angle(message)
        elif isinstance(message, p.Heartbeat):
            self._state, self._fault = message.state, message.fault
        elif isinstance(message, p.Emergency):
            self._state, self._fault = StandState.FAULT, message.fault
            self._angles.fail(DeviceError(f"{self.name}: the stand reports fault 0x{message.fault:02X} "
                                          f"({p.FAULT_TEXT.get(message.fault, 'unknown fault')})"))
        else:
            if isinstance(message, p.CommandReply) and message.op == p.OP_STREAM and message.status == p.ST_OK:
                # Here, in the reader's order, not in the caller's: the stream's first readings may follow at once.
                self._t0 = message.t0_s
                self._seq.reset()
            self._replies.put(message)

    def _on_angle(self, half: p.AngleHalf) -> None:
        if half.axis == 0:  # a lambda1 waiting for its partner is replaced: that reading is lost
            self._state, self._fault = half.state, half.fault
            self._half = half
            return
        first, self._half = self._half, None
        if first is None or first.seq != half.seq:  # a lone half: the sequence gap counts the reading as lost
            return
        lost = self._seq.feed(half.seq)
        if lost is None:
            return
        angles = (first.angle_deg, half.angle_deg)
        self._last_angles = (float(np.radians(angles[0])), float(np.radians(angles[1])))
        self._angles.append_stamped(self._time, self._t0 + self._seq.index / self.telemetry_hz, angles, lost)


def _param_reply(index: int, sub: int):
    return lambda r: isinstance(r, p.ParamReply) and r.index == index and r.sub == sub
