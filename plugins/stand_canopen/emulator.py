"""Two emulated CiA 402 drives: `canopen` LocalNodes with the generic EDS, on a python-can
bus, moving the shared EmulatedRig's stand.

Each drive keeps its state machine (controlword 0x6040, statusword 0x6041) and, while
operation is enabled in cyclic synchronous position mode, takes the target position of
its RPDO1 as the set-point of the next SYNC; the pair's set-points become the rig's
motion (plugins.sim.kinematics.SetpointTrack), so the module on the platter feels what
the drives do. On every SYNC each drive answers with TPDO1: position actual value
(encoder counts) and statusword. The SYNC counter keeps the drives on the host's grid.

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
from triadcal.plugins.emulation.rig import EmulatedRig
from triadcal.plugins.sim.kinematics import SetpointTrack

from . import protocol as p
from .driver import eds_path

COUNTS_PER_TURN = 2**20  # the generic EDS's encoder: 1048576 increments per turn
GRID_SETTLE_SYNCS = 20  # SYNCs that find the host's grid before the drives follow set-points


class _Drive:
    """One axis's CiA 402 state machine on a LocalNode."""

    def __init__(self, node: canopen.LocalNode, axis: int):
        self.node, self.axis = node, axis
        self.state = "switch on disabled"
        self.extra_bits = 0  # following error, internal limit
        self.target = 0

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
        self.network = canopen.Network(bus)
        self.network.notifier = can.Notifier(bus, self.network.listeners, 0.05)
        self._lock = threading.Lock()
        self.drives: list[_Drive] = []
        limits = rig.stand.limits
        for axis, node_id in enumerate(nodes):
            node = canopen.LocalNode(p.check_node(node_id), eds_path(""))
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
        self._grid: tuple[float, int, int] | None = None  # (time, counter, SYNCs since) of the host's grid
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
            drive.state = "fault"
            drive.node.sdo[p.OD_ERROR_CODE].raw = code
            self._hold(now)
            drive.node.emcy.send(code, 0x01)

    def close(self) -> None:
        for drive in self.drives:
            drive.node.nmt.stop_heartbeat()
        self.network.notifier.stop(0.5)
        self.network.bus.shutdown()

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
        elif index == p.OD_TARGET_POSITION:
            drive.target = int.from_bytes(data[:4], "little", signed=True)

    def _on_rpdo(self, drive: _Drive, data: bytes) -> None:
        try:
            drive.target = p.decode_rpdo(data)
        except ProtocolError:
            pass  # a drive ignores a PDO of the wrong length (and would send EMCY 0x8210)

    def _on_sync(self, cob_id: int, data: bytes, timestamp: float) -> None:
        try:
            counter = p.sync_counter(data)
        except ProtocolError:
            return
        t = self._grid_time(counter)
        enabled = all(d.state == "operation enabled" for d in self.drives)
        if enabled and (self._track is not None or self._grid[2] >= GRID_SETTLE_SYNCS):
            self._follow(t)
        elif self._track is not None:
            self._hold(t)
        actual = self._position_counts(t)
        for drive, counts in zip(self.drives, actual):
            if drive.node.nmt.state == "OPERATIONAL":
                self.network.send_message(p.TPDO1 + drive.node.id,
                                          p.encode_tpdo(p.DriveSample(counts, drive.statusword())))

    def _grid_time(self, counter: int | None) -> float:
        """The SYNC's time on the host's grid: one cycle period per count from the grid's origin,
        the earliest arrival less its count of periods (the least delayed SYNC) until the drives
        start following, fixed from then on."""
        now = self.rig.clock.now()
        if self._grid is None or counter is None:
            self._grid = (now, counter or 0, 0)
            return now
        t0, last, since = self._grid
        since += (counter - last) % 240 or 240
        if self._track is None:
            t0 = min(t0, now - since * self._period())
        self._grid = (t0, counter, since)
        return t0 + since * self._period()

    def _period(self) -> float:
        return self.drives[0].node.sdo[p.OD_CYCLE_PERIOD].raw * 1e-6

    def _follow(self, t: float) -> None:
        """The drives' set-points: the next SYNC's targets join the track the rig follows."""
        if self._track is None:
            self._track = SetpointTrack(t, self._period(), self.rig.timeline.position(t))
            self.rig.timeline.follow(t, self._track)
        self._track.append([float(p.to_rad(d.target, COUNTS_PER_TURN)) for d in self.drives])

    def _hold(self, t: float) -> None:
        self._track = None
        self.rig.stand.stop(t)

    def _position_counts(self, t: float) -> tuple[int, int]:
        angles = self.rig.virtual.angle_readings(np.array([t]))[0]
        return p.to_counts(float(angles[0]), COUNTS_PER_TURN), p.to_counts(float(angles[1]), COUNTS_PER_TURN)
