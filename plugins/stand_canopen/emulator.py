"""Two emulated CiA 402 drives: `canopen` LocalNodes with the generic EDS, on a python-can
bus, moving the shared EmulatedRig's stand.

Each drive keeps its state machine (controlword 0x6040, statusword 0x6041) and, while
operation is enabled in cyclic synchronous position mode, takes the target position of
its RPDO1 as the set-point of the next SYNC, at the time stamp beside it (0x1013); the
pair's set-points become the rig's motion (plugins.kinematics.SetpointTrack), so the
module on the platter feels what the drives do, on the host's own time base. On every
SYNC each drive answers with TPDO1: position actual value (encoder counts) and statusword.

Fault knobs, safe from any thread: `inject_emcy(axis, code)` (the drive faults and sends
EMCY), `trip_limit_switch(axis)` (the digital input and the statusword's internal limit),
`following_error(axis)` (statusword bit 13), `disconnect()` (the drives fall silent:
no heartbeat, no PDO, no SDO).
"""
from __future__ import annotations

import threading

import can
import canopen
import numpy as np

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.canopen_bus import close_network, eds_path, open_network
from triadcal.plugins.canopen_protocol import check_node
from triadcal.plugins.emulation.rig import EmulatedRig
from triadcal.plugins.kinematics import SetpointTrack

from . import protocol as p
from .driver import EDS

COUNTS_PER_TURN = 2**20  # the generic EDS's encoder: 1048576 increments per turn


class _Drive:
    """One axis's CiA 402 state machine on a LocalNode."""

    def __init__(self, node: canopen.LocalNode, axis: int):
        self.node, self.axis = node, axis
        self.state = "switch on disabled"
        self.extra_bits = 0  # following error, internal limit
        self.setpoint: p.Setpoint | None = None  # the latest RPDO1

    def statusword(self) -> int:
        return p.STATUSWORDS[self.state] | self.extra_bits

    def controlword(self, word: int) -> None:
        if self.state == "fault":
            if word & p.CW_FAULT_RESET:
                self.state, self.extra_bits = "switch on disabled", 0
            return
        if word & 0x0002 == 0:  # disable voltage
            self.state = "switch on disabled"
        elif word & 0x0004 == 0:  # quick stop
            if self.state == "operation enabled":
                self.state = "quick stop active"
        elif word & 0x000F == p.CW_ENABLE_OPERATION and self.state in ("switched on", "operation enabled"):
            self.state = "operation enabled"
        elif word & 0x000F == p.CW_SWITCH_ON and self.state in ("ready to switch on", "switched on"):
            self.state = "switched on"
        elif word & 0x000F == p.CW_SHUTDOWN:
            self.state = "ready to switch on"


class StandCanopenEmulator:
    def __init__(self, rig: EmulatedRig, bus: can.BusABC, *, nodes=(0x21, 0x22), serial_number: int = 1):
        self.rig = rig
        self.network = open_network(lambda: bus, "emulated stand-canopen")
        self._lock = threading.Lock()
        self.drives: list[_Drive] = []
        limits = rig.stand.limits
        for axis, node_id in enumerate(nodes):
            node = canopen.LocalNode(check_node(node_id), eds_path("", EDS))
            self.network.add_node(node)
            drive = _Drive(node, axis)
            self.drives.append(drive)
            od = node.sdo
            od[p.OD_IDENTITY][2].raw = 0x0402_0001
            od[p.OD_IDENTITY][4].raw = serial_number
            od[p.OD_MAX_PROFILE_VELOCITY].raw = round(limits.peak_rate_rad_s / (2 * np.pi) * COUNTS_PER_TURN)
            od[p.OD_MAX_ACCELERATION].raw = round(limits.peak_acc_rad_s2 / (2 * np.pi) * COUNTS_PER_TURN)
            span = (limits.lambda1_range_rad, limits.lambda2_range_rad)[axis]
            if span is not None:
                od[p.OD_SOFTWARE_LIMIT][1].raw = p.to_counts(span[0], COUNTS_PER_TURN)
                od[p.OD_SOFTWARE_LIMIT][2].raw = p.to_counts(span[1], COUNTS_PER_TURN)
            node.add_write_callback(lambda index, subindex, od, data, drive=drive: self._on_write(drive, index, data))
            node.add_read_callback(lambda index, subindex, od, drive=drive: self._on_read(drive, index))
            self.network.subscribe(p.RPDO1 + node_id, lambda cob, data, ts, drive=drive: self._on_rpdo(drive, data))
            node.nmt.state = "PRE-OPERATIONAL"  # boot-up
        self.network.subscribe(p.SYNC_ID, self._on_sync)
        self._track: SetpointTrack | None = None
        self._pending_emcy: list[tuple[int, int]] = []

    # --- fault knobs ---

    def inject_emcy(self, axis: int = 0, code: int = 0x8611) -> None:
        with self._lock:
            self._pending_emcy.append((axis, code))

    def trip_limit_switch(self, axis: int = 0) -> None:
        drive = self.drives[axis]
        drive.node.sdo[p.OD_DIGITAL_INPUTS].raw = p.DI_POSITIVE_LIMIT
        drive.extra_bits |= p.SW_INTERNAL_LIMIT

    def following_error(self, axis: int = 0) -> None:
        self.drives[axis].extra_bits |= p.SW_FOLLOWING_ERROR

    def disconnect(self) -> None:
        for drive in self.drives:
            drive.node.nmt.stop_heartbeat()
        self.network.unsubscribe(p.SYNC_ID)
        for drive in self.drives:
            self.network.unsubscribe(drive.node.sdo.rx_cobid)

    # --- the host's polling ---

    def poll(self, now: float) -> None:
        with self._lock:
            pending, self._pending_emcy = self._pending_emcy, []
        for axis, code in pending:
            drive = self.drives[axis]
            drive.node.sdo[p.OD_ERROR_CODE].raw = code
            drive.node.emcy.send(code, 0x01)  # first, as a drive does: its statusword follows
            drive.state = "fault"
            self._hold(now)

    def close(self) -> None:
        for drive in self.drives:
            drive.node.nmt.stop_heartbeat()
        close_network(self.network)

    # --- the bus (the notifier's thread) ---

    def _on_read(self, drive: _Drive, index: int):
        if index == p.OD_STATUSWORD:
            return drive.statusword()
        if index == p.OD_POSITION_ACTUAL:
            return self._position_counts(self.rig.clock.now())[drive.axis]
        return None

    def _on_write(self, drive: _Drive, index: int, data: bytes) -> None:
        if index == p.OD_CONTROLWORD:
            before = drive.state
            drive.controlword(int.from_bytes(data[:2], "little"))
            if before == "operation enabled" and drive.state != before:
                self._hold(self.rig.clock.now())

    def _on_rpdo(self, drive: _Drive, data: bytes) -> None:
        try:
            drive.setpoint = p.decode_rpdo(data)
        except ProtocolError:
            pass  # a drive ignores a PDO of the wrong length (and would send EMCY 0x8210)

    def _on_sync(self, cob_id: int, data: bytes, timestamp: float) -> None:
        try:
            p.sync_counter(data)
        except ProtocolError:
            return
        now = self.rig.clock.now()
        setpoints = [d.setpoint for d in self.drives]
        enabled = all(d.state == "operation enabled" for d in self.drives) and None not in setpoints
        if enabled:  # this SYNC's time: the stamp of the next one's set-point, less one period
            t_next = p.unwrap_stamp(setpoints[0].stamp_us, now)
            t = t_next - self._period()
            if self._track is None:
                self._track = SetpointTrack(t, self._period(), self.rig.timeline.position(t))
                self.rig.timeline.follow(t, self._track)
            self._track.append(round((t_next - self._track.t0_s) / self._period()),
                               [float(p.to_rad(s.target_counts, COUNTS_PER_TURN)) for s in setpoints])
        else:
            t = now
            if self._track is not None:
                self._hold(t)
        actual = self._position_counts(t)
        for drive, counts in zip(self.drives, actual):
            if drive.node.nmt.state == "OPERATIONAL":
                self.network.send_message(p.TPDO1 + drive.node.id,
                                          p.encode_tpdo(p.DriveSample(counts, drive.statusword())))

    def _period(self) -> float:
        return int.from_bytes(self.drives[0].node.get_data(p.OD_CYCLE_PERIOD, 0)[:4], "little") * 1e-6

    def _hold(self, t: float) -> None:
        self._track = None
        self.rig.stand.stop(t)

    def _position_counts(self, t: float) -> tuple[int, int]:
        angles = self.rig.virtual.angle_readings(np.array([t]))[0]
        return p.to_counts(float(angles[0]), COUNTS_PER_TURN), p.to_counts(float(angles[1]), COUNTS_PER_TURN)
