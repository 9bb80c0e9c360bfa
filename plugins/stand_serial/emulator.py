"""An emulated serial stand: speaks protocol.py on a byte link, moves the shared EmulatedRig.

Fault knobs for tests and demos, safe from any thread (poll() carries them out): `mute`
(keeps reading, answers nothing, streams nothing: a stand that stopped answering),
`corrupt_next(n)` (the next n lines go out with a wrong checksum), `disconnect()` (drops
the link), `inject_fault(code)` (a drive fault: the stand stops and reports it).

The stand samples and stamps its telemetry on its own clock, and the link delays it
(`timing`: plugins.emulation.timing; the default is exact, on the rig's clock).

Like a stand with a host watchdog, it stops when its link drops (the TCP peer closes or
is dropped): a host that can no longer command the stop must not leave it running.
"""
from __future__ import annotations

import numpy as np

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.emulation.rig import EmulatedRig, Rejected, due_samples
from triadcal.plugins.emulation.timing import IDEAL, DelayedDelivery, DeviceClock, LinkTiming
from triadcal.plugins.line_framing import MAX_LINE, parse_number

from . import protocol as p

REJECTION_CODES = {"range": "E10", "rate": "E11", "acc": "E12", "fault": "E20"}


class StandSerialEmulator:
    def __init__(self, rig: EmulatedRig, link, *, model: str = "EMU-2AX", serial_number: str = "0001",
                 firmware: str = "1.0", timing: LinkTiming = IDEAL, rng: np.random.Generator | None = None):
        self.rig, self.link = rig, link
        self.clock = DeviceClock(timing)
        self._delivery = DelayedDelivery(timing, rng if rng is not None else np.random.default_rng(0))
        self.identity = {"model": model, "serial": serial_number, "fw": firmware}
        self.commands: list[str] = []  # every command received, answered or not
        self.mute = False
        self._corrupt = 0
        self._requests: list[str] = []  # knobs to carry out at the next poll
        self._session = None
        self._pending = b""
        self._rate_hz = 0.0
        self._stream_t0 = 0.0
        self._seq = 0
        self._handlers = {"ID": self._id, "LIMITS": self._limits, "STATUS": self._status, "MOVE": self._move,
                          "HARM": self._run_trajectory, "PLAN": self._run_trajectory, "STOP": self._stop,
                          "CLEAR": self._clear, "STREAM": self._stream}

    # --- knobs ---

    def corrupt_next(self, n: int = 1) -> None:
        self._corrupt += n

    def disconnect(self) -> None:
        self._requests.append("disconnect")

    def inject_fault(self, code: str = "F02") -> None:
        self._requests.append(code)

    # --- the loop ---

    def poll(self, now: float) -> None:
        # The readings due up to now were taken before anything this poll carries out.
        if self._rate_hz > 0 and not self.mute:
            self._write_telemetry(now)
        while self._requests:
            request = self._requests.pop(0)
            if request == "disconnect":
                self.link.drop()
                self._delivery.clear()
                self.rig.stand.stop(now)
            else:
                self.rig.stand.inject_fault(now, request)
                # Behind the readings already taken, on the same link: they must not arrive after it.
                self._delivery.send([now], [p.encode_fault(request, p.FAULT_CODES.get(request, "fault"))])
        was_connected = self.link.connected
        data = self.link.read()
        if was_connected and not self.link.connected:
            self.rig.stand.stop(now)
        if self.link.session != self._session:  # a new client: a fresh start
            self._session, self._pending, self._rate_hz = self.link.session, b"", 0.0
            self._delivery.clear()
        self._pending += data
        *lines, self._pending = self._pending.split(b"\n")
        if len(self._pending) > MAX_LINE:
            self._pending = b""
            self._write(p.encode_err("?", "E04", "line too long"))
        for line in lines:
            reply = self._handle(line, now)
            if not self.mute:
                self._write(reply)
        if arrived := self._delivery.arrived(now):
            self.link.write(b"".join(arrived))

    def close(self) -> None:
        self.link.close()

    def _write(self, line: bytes) -> None:
        self.link.write(self._maybe_corrupted(line))

    def _maybe_corrupted(self, line: bytes) -> bytes:
        if self._corrupt > 0:
            self._corrupt -= 1
            line = line[:2] + bytes([line[2] ^ 0x01]) + line[3:]  # the checksum no longer matches
        return line

    def _handle(self, line: bytes, now: float) -> bytes:
        try:
            name, args = p.parse_command(line)
        except ProtocolError as exc:
            return p.encode_err("?", "E03" if "checksum" in str(exc) else "E02", str(exc))
        self.commands.append(name)
        handler = self._handlers.get(name)
        if handler is None:
            return p.encode_err(name, "E01", f"unknown command {name}")
        try:
            return handler(name, args, now)
        except ProtocolError as exc:
            return p.encode_err(name, "E02", str(exc))
        except Rejected as exc:
            return p.encode_err(name, REJECTION_CODES[exc.kind], str(exc))

    def _write_telemetry(self, now: float) -> None:
        # The stand samples on its own clock: its sample k is due at its clock's t0 + k / rate.
        k, t_device = due_samples(self._seq, self._stream_t0, self._rate_hz, float(self.clock.device_time(now)))
        if not len(k):
            return
        t = self.clock.true_time(t_device)
        readings = np.degrees(self.rig.virtual.angle_readings(t))
        stand = self.rig.stand
        lines = [self._maybe_corrupted(p.encode_telemetry(int(kk), float(td), float(r[0]), float(r[1]),
                                                          stand.state(float(tt))))
                 for kk, td, tt, r in zip(k, t_device, t, readings)]
        self._seq = int(k[-1]) + 1
        self._delivery.send(t, lines)

    # --- commands ---

    def _id(self, name, args, now):
        return p.encode_ok(name, **self.identity)

    def _limits(self, name, args, now):
        return p.encode_ok(name, **p.limits_fields(self.rig.stand.limits))

    def _status(self, name, args, now):
        stand = self.rig.stand
        angles = np.degrees(self.rig.timeline.position(now))
        return p.encode_ok(name, **p.status_fields(stand.state(now), angles, stand.fault))

    def _move(self, name, args, now):
        if len(args) != 2:
            raise ProtocolError("MOVE takes l1_deg l2_deg")
        target = tuple(np.radians(parse_number(a, f"MOVE lambda{i + 1}")) for i, a in enumerate(args))
        return p.encode_ok(name, s=self.rig.stand.move_to(now, target))

    def _run_trajectory(self, name, args, now):
        return p.encode_ok(name, s=self.rig.stand.run_trajectory(now, p.parse_trajectory(name, args)))

    def _stop(self, name, args, now):
        self.rig.stand.stop(now)
        return p.encode_ok(name)

    def _clear(self, name, args, now):
        self.rig.stand.clear_fault()
        return p.encode_ok(name)

    def _stream(self, name, args, now):
        if len(args) != 1:
            raise ProtocolError("STREAM takes rate_hz (0 stops)")
        rate = parse_number(args[0], "STREAM rate")
        if not 0 <= rate <= 1000:
            raise ProtocolError("STREAM rate must be 0..1000 Hz")
        self._rate_hz, self._stream_t0, self._seq = rate, float(self.clock.device_time(now)), 0
        return p.encode_ok(name, hz=rate)
