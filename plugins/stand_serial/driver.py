"""The serial stand driver: the Stand API over the ASCII line protocol, on any pyserial URL."""
from __future__ import annotations

import logging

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
    StandStatus,
)
from triadcal.plugins.line_framing import MAX_LINE
from triadcal.plugins.wire import DeviceTimeSync, SequenceCounter, SerialLink, StreamBuffer, open_serial_url

from . import protocol as p

log = logging.getLogger(__name__)

PLUGIN = "stand_serial"  # the entry-point name, as DeviceInfo.plugin


class SerialStand(Stand):
    """Opens the port, reads the stand's identity and limits, and keeps its angle
    telemetry streaming until closed. Commands wait for their reply at most timeout_s."""

    def __init__(self, url: str, *, baudrate: int = 115200, telemetry_hz: float = 100.0, timeout_s: float = 1.0,
                 max_corrupt_lines: int = 0, time_sync: DeviceTimeSync | None = None, open_port=open_serial_url,
                 name: str = "stand-serial"):
        self.url, self.baudrate, self.telemetry_hz, self.timeout_s = url, baudrate, telemetry_hz, timeout_s
        self.max_corrupt_lines = max_corrupt_lines
        self.name = name
        self.info = DeviceInfo("stand", PLUGIN)
        self.limits = None  # read from the stand by open()
        self.corrupt_lines = 0
        self._time = time_sync or DeviceTimeSync(MonotonicClock())
        self._pending = b""
        self._seq = SequenceCounter(p.MAX_SEQ)
        self._angles = StreamBuffer(2, name)
        self._link = SerialLink(url, baudrate, name, self._on_bytes, self._angles, open_port)

    # --- Stand API ---

    def open(self) -> None:
        self._link.open()
        try:
            ident = self._command("ID").fields
            self.info = DeviceInfo("stand", PLUGIN, ident.get("model", ""), ident.get("serial", ""),
                                   ident.get("fw", ""))
            self.limits = p.parse_limits(self._command("LIMITS").fields)
            self._command("STREAM", float(self.telemetry_hz))
            self._angles.expect(True)
        except DeviceError:
            self.close()
            raise

    def close(self) -> None:
        if not self._link.is_open:
            return
        self._angles.end_before_close(lambda: self._command("STREAM", 0.0), "the telemetry")
        self._angles.expect(False)
        self._link.close()

    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        if problems := self.limits.position_violations(lambda1_rad, lambda2_rad):
            raise LimitError("; ".join(problems))
        self._command("MOVE", float(np.degrees(lambda1_rad)), float(np.degrees(lambda2_rad)))

    def run_trajectory(self, trajectory: Trajectory) -> None:
        problems = self.limits.violations(trajectory)
        if problems:
            raise LimitError(f"{self.name}: the stand cannot run this trajectory: {'; '.join(problems)}")
        try:
            line = p.trajectory_command(trajectory)
        except ProtocolError as exc:
            raise DeviceError(f"{self.name}: {exc}") from None
        self._send_and_wait(line, line.split(b" ")[0].decode())

    def stop(self) -> None:
        """Commands the stop whatever the stream's state (also after a fault); raises the
        DeviceError that kept it from being confirmed, after logging it."""
        try:
            self._command("STOP", check_stream=False)
        except DeviceError as exc:
            log.warning("%s: STOP not confirmed: %s", self.name, exc)
            raise

    def status(self) -> StandStatus:
        state, angles_deg, fault = p.parse_status(self._command("STATUS", check_stream=False).fields)
        text = None if fault is None else f"{fault} {p.FAULT_CODES.get(fault, 'unknown fault')}"
        return StandStatus(state, (float(np.radians(angles_deg[0])), float(np.radians(angles_deg[1]))), text)

    def read_angles(self) -> AngleBlock:
        taken = self._angles.take(self.timeout_s)
        return AngleBlock(taken.t, np.radians(taken.rows), taken.lost, taken.t_device, taken.t_received)

    def clear_fault(self) -> None:
        """Clears a drive fault the stand latched, so that the stream and commands work again."""
        self._command("CLEAR", check_stream=False)
        self._angles.clear_error()

    # --- the link ---

    def _command(self, name: str, *args, check_stream: bool = True) -> p.Reply:
        return self._send_and_wait(p.encode_command(name, *args), name, check_stream)

    def _send_and_wait(self, line: bytes, name: str, check_stream: bool = True) -> p.Reply:
        error = self._angles.error
        refuse = error if check_stream or isinstance(error, DeviceDisconnected) else None
        reply = self._link.exchange(line, lambda r: r.command == name, name, self.timeout_s, refuse)
        if not reply.ok:
            text = f"{self.name}: {name} refused: {reply.code} {reply.message or p.ERROR_CODES.get(reply.code, '')}"
            raise (LimitError if reply.code in p.LIMIT_ERRORS else DeviceError)(text)
        return reply

    def _on_bytes(self, data: bytes) -> None:
        self._pending += data
        *lines, self._pending = self._pending.split(b"\n")
        if len(self._pending) > MAX_LINE:
            lines.append(self._pending)
            self._pending = b""
        for line in lines:
            self._on_line(line)

    def _on_line(self, line: bytes) -> None:
        self._angles.touch()
        try:
            message = p.parse_stand_line(line)
        except ProtocolError as exc:
            self.corrupt_lines += 1
            if self.corrupt_lines > self.max_corrupt_lines:
                self._angles.fail(ProtocolError(f"{self.name}: corrupt line from the stand ({exc})"))
            return
        if isinstance(message, p.Telemetry):
            lost = self._seq.feed(message.seq)
            if lost is not None:
                self._angles.append_stamped(self._time, message.t_s, message.angles_deg, lost)
        elif isinstance(message, p.Reply):
            self._link.replies.put(message)
        else:
            text = message.message or p.FAULT_CODES.get(message.code, "unknown fault")
            self._angles.fail(DeviceError(f"{self.name}: the stand reports fault {message.code}: {text}"))
