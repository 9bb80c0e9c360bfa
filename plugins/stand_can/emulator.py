"""An emulated CAN stand: answers protocol.py frames on a python-can bus and moves the
shared EmulatedRig. Heartbeats and telemetry follow the simulated clock.

Fault knobs: `mute` (silent: no replies, no heartbeat, no telemetry; on CAN this is
also what an unplugged stand looks like), `corrupt_next(n)` (the next n telemetry
frames go out with 7 data bytes), `inject_fault(code)` (a drive fault: EMCY frame at
the next poll). All are safe from any thread.

The stand samples its telemetry on its own clock (the STREAM reply's t0 is that clock's
reading), and the bus delivers it late (`timing`: plugins.emulation.timing; the default
is exact, on the rig's clock).
"""
from __future__ import annotations

import can
import numpy as np

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.emulation.rig import EmulatedRig, Rejected, due_samples
from triadcal.plugins.emulation.timing import IDEAL, DelayedDelivery, DeviceClock, LinkTiming

from . import protocol as p

REJECTION_STATUS = {"range": 0x10, "rate": 0x11, "acc": 0x12, "fault": 0x20}
FAULT_BY_CODE = {"F01": 0x01, "F02": 0x02, "F03": 0x03, "F04": 0x04}
READ_ONLY = (p.P_LIMITS, p.P_IDENTITY)


class StandCanEmulator:
    def __init__(self, rig: EmulatedRig, bus: can.BusABC, *, node: int = 0x10, heartbeat_hz: float = 10.0,
                 model_code: int = 2, firmware: int = 100, serial_number: int = 1, timing: LinkTiming = IDEAL,
                 rng: np.random.Generator | None = None):
        self.rig, self.bus, self.node = rig, bus, p.check_node(node)
        self.clock = DeviceClock(timing)
        self._delivery = DelayedDelivery(timing, rng if rng is not None else np.random.default_rng(0))
        self.heartbeat_hz = heartbeat_hz
        self.commands: list[str] = []
        self.mute = False
        self._corrupt = 0
        self._params: dict = {}
        self._read_only = {(p.P_IDENTITY, 0): model_code, (p.P_IDENTITY, 1): firmware, (p.P_IDENTITY, 2): serial_number,
                           **{(p.P_LIMITS, s): v for s, v in p.limits_params(rig.stand.limits).items()}}
        self._rate_hz = 0
        self._t0 = 0.0
        self._seq = 0
        self._next_heartbeat = 0.0
        self._fault = 0
        self._requested_fault = 0

    def corrupt_next(self, n: int = 1) -> None:
        self._corrupt += n

    def inject_fault(self, fault: int = 0x02) -> None:
        self._requested_fault = fault

    def poll(self, now: float) -> None:
        # The readings due up to now go out first, as a real stand would have sent them by now:
        # a late poll must not stamp a state from before a fault or a RUN after the EMCY or the reply.
        if self._rate_hz and not self.mute:
            self._write_telemetry(now)
        for pair in self._delivery.arrived(now):
            for frame in pair:
                self._send(frame)
        if self._requested_fault:
            self._fault, self._requested_fault = self._requested_fault, 0
            code = next((k for k, v in FAULT_BY_CODE.items() if v == self._fault), "F01")
            self.rig.stand.inject_fault(now, code)
            # Behind the readings already taken, on the same link: they must not arrive after it.
            self._delivery.send([now], [(p.encode_emergency(self.node, self._fault),)])
        while (message := self.bus.recv(timeout=0)) is not None:
            if message.is_extended_id or message.is_remote_frame:
                continue
            try:
                request = p.decode(self.node, p.CanFrame(message.arbitration_id, bytes(message.data)))
            except ProtocolError:
                continue
            if isinstance(request, (p.Command, p.Param)):
                reply = self._handle(request, now)
                if not self.mute:
                    self._send(reply)
        if self.mute:
            return
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + 1.0 / self.heartbeat_hz
            self._send(p.encode_heartbeat(self.node, self.rig.stand.state(now), self._fault))

    def close(self) -> None:
        self.bus.shutdown()

    def _send(self, frame: p.CanFrame) -> None:
        self.bus.send(can.Message(arbitration_id=frame.arbitration_id, data=frame.data, is_extended_id=False))

    def _handle(self, request, now: float) -> p.CanFrame:
        if isinstance(request, p.Param):
            return self._param(request)
        op = request.op
        self.commands.append(p.OPS.get(op, f"0x{op:02X}"))
        status, t0 = p.ST_OK, 0.0
        try:
            if op == p.OP_MOVE:
                target = (np.radians(self._params.get((p.P_TARGET, 0), 0) * p.PARAM_ANGLE_LSB_DEG),
                          np.radians(self._params.get((p.P_TARGET, 1), 0) * p.PARAM_ANGLE_LSB_DEG))
                self.rig.stand.move_to(now, target)
            elif op in (p.OP_RUN_HARMONIC, p.OP_RUN_PLAN):
                self.rig.stand.run_trajectory(now, p.trajectory_from_params(op, self._params))
            elif op == p.OP_STOP:
                self.rig.stand.stop(now)
            elif op == p.OP_STREAM:
                t0 = float(self.clock.device_time(now))
                self._rate_hz, self._t0, self._seq = request.arg, t0, 0
            elif op == p.OP_CLEAR_FAULT:
                self.rig.stand.clear_fault()
                self._fault = 0
            else:
                status = 0x01
        except ProtocolError:
            status = 0x21
        except Rejected as exc:
            status = REJECTION_STATUS[exc.kind]
        return p.encode_command_reply(self.node, op, status, t0)

    def _param(self, request: p.Param) -> p.CanFrame:
        key = (request.index, request.sub)
        if request.read:
            value = self._read_only.get(key, self._params.get(key))
            status = p.ST_OK if value is not None else 0x01
            return p.encode_param_reply(self.node, request.index, request.sub, status, value or 0)
        if request.index in READ_ONLY:
            return p.encode_param_reply(self.node, request.index, request.sub, 0x03)
        if request.index not in (p.P_TARGET, p.P_HARMONIC, p.P_PLAN, p.P_PLAN_POSITION):
            return p.encode_param_reply(self.node, request.index, request.sub, 0x01)
        self._params[key] = request.value
        return p.encode_param_reply(self.node, request.index, request.sub, p.ST_OK, request.value)

    def _write_telemetry(self, now: float) -> None:
        # Sample k is due at the stand's clock's t0 + k / rate; the frames carry only k.
        k, t_device = due_samples(self._seq, self._t0, self._rate_hz, float(self.clock.device_time(now)))
        if not len(k):
            return
        t = self.clock.true_time(t_device)
        readings = np.degrees(self.rig.virtual.angle_readings(t))
        frames = []
        for kk, tt, r in zip(k, t, readings):
            state = self.rig.stand.state(float(tt))
            l1 = p.encode_angle(self.node, 0, int(kk), float(r[0]), state, self._fault)
            if self._corrupt:
                self._corrupt -= 1
                l1 = p.CanFrame(l1.arbitration_id, l1.data[:7])
            frames.append((l1, p.encode_angle(self.node, 1, int(kk), float(r[1]))))
        self._delivery.send(t, frames)
        self._seq = int(k[-1]) + 1
