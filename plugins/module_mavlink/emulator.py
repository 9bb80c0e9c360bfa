"""An emulated flight controller: the triad on the shared EmulatedRig's platter as the IMU of a
MAVLink vehicle, on any byte link (a UdpLink, a PtyLink, a TcpLink), encoded by pymavlink.

It sends its HEARTBEAT every second of the rig's clock and answers MAV_CMD_SET_MESSAGE_INTERVAL
for the IMU messages of `messages` (others are UNSUPPORTED): each one it is asked for streams
at that interval, time_usec on the rig's clock. `commands` makes it a vehicle that sets no
rate: "ignore" (a telemetry router, a log replay: COMMAND_LONG goes unanswered) or "deny"
(every command MAV_RESULT_DENIED); either streams all of `messages` unasked at `stream_hz`
from the start (the rig's rate by default). "ignore" with `mute` is a vehicle that neither
answers nor streams.

Accelerations are the VirtualRig's outputs (mV) less their nominal zero offset, at the
message's nominal scale: `to_units(name, mV)` maps them, and so the rig's truth, into the
message's units (a flight controller's nominal offset is 0). HIGHRES_IMU also carries a gyro
without errors: the platter's true rate in the instrument frame, rad/s.

Fault knobs, safe from any thread: `mute` (the IMU stream stops, heartbeats go on),
`send_garbage(n)` (n random bytes at the next poll), `skip_next(n)` (n IMU messages never
sent, their sequence numbers used: a gap), `disconnect()` (drops the link at the next poll).
"""
from __future__ import annotations

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from triadcal.estimator.gyro.simulate import true_rate_dps
from triadcal.plugins.emulation.links import LinkReader
from triadcal.plugins.emulation.rig import EmulatedRig, due_samples

from . import protocol as p

DATAGRAM_BYTES = 1400  # writes of whole messages up to this size (one UDP datagram each)
HEARTBEAT_S = 1.0
COMMAND_MODES = ("answer", "ignore", "deny")


class ModuleMavlinkEmulator:
    def __init__(self, rig: EmulatedRig, link, *, messages=tuple(p.IMU_MESSAGES), raw_per_g: float = 4096.0,
                 system: int = 1, component: int = mavlink.MAV_COMP_ID_AUTOPILOT1, commands: str = "answer",
                 stream_hz: float | None = None, mute: bool = False):
        if commands not in COMMAND_MODES:
            raise ValueError(f"commands must be one of {', '.join(COMMAND_MODES)}, got {commands!r}")
        self.rig, self.link = rig, link
        self.commands = commands
        self.stream_hz = float(stream_hz or rig.config.sample_rate_hz)
        self._reader = LinkReader(link)
        self.messages = {name: p.IMU_MESSAGES[name] for name in messages}
        per_mV = 1.0 / np.asarray(rig.config.K_nominal, dtype=float)
        self.scale_per_mV = {name: (m.nominal_per_g or raw_per_g) * per_mV for name, m in self.messages.items()}
        self._zero_mV = np.asarray(rig.config.W0_nominal, dtype=float)
        self.system, self.component = system, component
        self.mute = mute
        self._garbage = 0
        self._skip = 0
        self._rng = np.random.default_rng(rig.virtual.rng.integers(2**63))  # its own: garbage draws
        self._reset()

    def _reset(self, now: float = 0.0) -> None:
        self._encoder = p.Encoder(self.system, self.component)
        self._decoder = p.Decoder()
        self._streams: dict[int, list] = {}  # message id -> [t0, rate_hz, next index]
        if self.commands != "answer":  # a vehicle that sets no rate streams what it has unasked
            self._streams = {m.id: [now, self.stream_hz, 0] for m in self.messages.values()}
        self._next_heartbeat = -np.inf

    # --- fault knobs ---

    def send_garbage(self, n: int = 64) -> None:
        self._garbage += n

    def skip_next(self, n: int = 1) -> None:
        self._skip += n

    def disconnect(self) -> None:
        self._reader.disconnect()

    # --- the host's polling ---

    def poll(self, now: float) -> None:
        data, fresh = self._reader.read()
        if fresh:
            self._reset(now)
        commands = [msg for msg in self._decoder.feed(data) if msg.get_type() == "COMMAND_LONG"]
        out = [] if self.commands == "ignore" else [self._answer(msg, now) for msg in commands]
        if now >= self._next_heartbeat:
            out.append(self._encoder.encode(p.heartbeat(gcs=False)))
            self._next_heartbeat = now + HEARTBEAT_S
        if self._garbage:
            out.append(self._rng.integers(0, 256, self._garbage, dtype=np.uint8).tobytes())
            self._garbage = 0
        if not self.mute:
            for message_id, stream in self._streams.items():
                out += self._imu(message_id, stream, now)
        self._write(out)

    def close(self) -> None:
        self.link.close()

    # --- the vehicle ---

    def _answer(self, msg, now: float) -> bytes:
        if self.commands == "deny":
            result = mavlink.MAV_RESULT_DENIED
        elif msg.command != mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        elif (imu := p.IMU_BY_ID.get(int(msg.param1))) is None or imu.name not in self.messages:
            result = mavlink.MAV_RESULT_UNSUPPORTED
        elif msg.param2 < 0:
            self._streams.pop(imu.id, None)
            result = mavlink.MAV_RESULT_ACCEPTED
        else:
            rate = self.rig.config.sample_rate_hz if msg.param2 == 0 else 1e6 / msg.param2
            self._streams[imu.id] = [now, rate, 0]
            result = mavlink.MAV_RESULT_ACCEPTED
        return self._encoder.encode(mavlink.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(),
                                                                        msg.get_srcComponent()))

    def _imu(self, message_id: int, stream: list, now: float) -> list[bytes]:
        t0, rate, start = stream
        k, t = due_samples(start, t0, rate, self.rig.timeline.final_until(now))
        if not len(k):
            return []
        stream[2] = int(k[-1]) + 1
        imu = p.IMU_BY_ID[message_id]
        virtual, config = self.rig.virtual, self.rig.config
        acc = self.to_units(imu.name, virtual.outputs(t))
        # A module that reports its temperature (a warming one) gives its sensor's readings; else a steady one.
        temp = virtual.temperature_readings(t) if config.reports_temperature else config.true_temperature_C(t)
        # HIGHRES_IMU's gyro: the platter's true rate (a gyro without errors), rad/s as MAVLink defines it.
        gyro = np.radians(true_rate_dps(virtual.config, t, None))  # the stand timeline's motion
        frames = []
        for tt, (x, y, z), temp_C, rates in zip(t, acc, temp, gyro):
            msg = self._message(imu, float(tt), float(x), float(y), float(z), float(temp_C), rates)
            if self._skip:
                self._skip -= 1
                self._encoder.encode(msg)  # its sequence number is used: the host sees a gap
                continue
            frames.append(self._encoder.encode(msg))
        return frames

    def to_units(self, name: str, mV):
        """Outputs (or offsets) in mV as the message `name` carries them."""
        return (np.asarray(mV) - self._zero_mV) * self.scale_per_mV[name]

    @staticmethod
    def _message(imu: p.ImuMessage, t: float, x: float, y: float, z: float, temp_C: float, gyro_rad_s: np.ndarray):
        if imu.name == "HIGHRES_IMU":
            return mavlink.MAVLink_highres_imu_message(round(t * 1e6), x, y, z, *map(float, gyro_rad_s), 0, 0, 0, 0, 0,
                                                       0, temp_C, 0b1_0000_0011_1111)  # acc, gyro and temperature
        counts = [int(np.clip(round(v), -32768, 32767)) for v in (x, y, z)]
        centi = round(temp_C * 100) or 1  # the extension's 0 says "no temperature"
        if imu.name == "SCALED_IMU":
            return mavlink.MAVLink_scaled_imu_message(round(t * 1e3), *counts, 0, 0, 0, 0, 0, 0, centi)
        return mavlink.MAVLink_raw_imu_message(round(t * 1e6), *counts, 0, 0, 0, 0, 0, 0, 0, centi)

    def _write(self, frames: list[bytes]) -> None:
        batch = b""
        for frame in frames:
            if batch and len(batch) + len(frame) > DATAGRAM_BYTES:
                self.link.write(batch)
                batch = b""
            batch += frame
        if batch:
            self.link.write(batch)
