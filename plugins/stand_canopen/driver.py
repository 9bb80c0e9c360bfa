"""The CANopen stand: two CiA 402 drives, one per axis, through the `canopen` library on a
python-can bus (docs/protocols/stand-canopen.md).

open() reads each drive's identity, encoder resolution and limits by SDO, sets the SYNC
period, the heartbeat and TPDO1 (0x6064 and 0x6041 on every SYNC), enables the drives in
cyclic synchronous position mode and starts them with NMT. The host is the SYNC producer:
a thread sends, each period of the context clock, both drives' set-points (RPDO1: 0x607A
and the next SYNC's time as 0x1013) taken from the stand's commanded motion, then the
SYNC; each drive's TPDO answers that SYNC, and the reading is stamped with the SYNC's time.
Moves and trajectories are planned on the stands' shared planner (plugins.kinematics.StandTimeline),
so a move is the same quintic as on every other stand.

A lost heartbeat, an EMCY, a statusword with a fault, a following error or an internal
limit (limit switch) quick-stops both drives and ends the stream with one line saying what.
"""
from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable

import can
import canopen
import numpy as np
from canopen.sdo.exceptions import SdoError

from triadcal.estimator.trajectory import Trajectory
from triadcal.plugins.api import (
    AngleBlock,
    Clock,
    DeviceDisconnected,
    DeviceError,
    DeviceInfo,
    DeviceTimeout,
    LimitError,
    MonotonicClock,
    ProtocolError,
    Stand,
    StandState,
    StandStatus,
)
from triadcal.plugins.canopen_bus import HeartbeatWatch, close_network, open_network
from triadcal.plugins.canopen_protocol import Emergency, check_node
from triadcal.plugins.kinematics import StandTimeline
from triadcal.plugins.wire import StreamBuffer

from . import protocol as p

log = logging.getLogger(__name__)

PLUGIN = "stand_canopen"
SYNC_IDLE_S = 0.0005  # real seconds the SYNC thread sleeps between looks at the clock
HEARTBEAT_MS = 100
OPEN_SYNCS = 10  # open() returns once both drives answered this many SYNCs
EDS = "cia402_drive.eds"  # the generic drive's, in resources/eds


class CanopenStand(Stand):
    def __init__(self, bus_factory: Callable[[], can.BusABC], *, nodes=(0x21, 0x22), eds=(None, None),
                 sync_hz: float = 100.0, timeout_s: float = 1.0, clock: Clock | None = None,
                 name: str = "stand-canopen"):
        self._bus_factory, self.name = bus_factory, name
        self.nodes = tuple(check_node(n) for n in nodes)
        if len(self.nodes) != 2 or self.nodes[0] == self.nodes[1]:
            raise ValueError(f"{name}: two distinct node ids, one per axis, not {nodes}")
        self.eds = tuple(str(e) for e in eds)
        self.sync_hz, self.timeout_s = float(sync_hz), float(timeout_s)
        self.clock = clock or MonotonicClock()
        self.info = DeviceInfo("stand", PLUGIN)
        self.limits = None
        self.network: canopen.Network | None = None
        self._drives: list = []
        self._counts = (1.0, 1.0)
        self._angles = StreamBuffer(2, name)
        self._timeline: StandTimeline | None = None
        self._lock = threading.Lock()
        self._pending: list[collections.deque] = [collections.deque(), collections.deque()]  # SYNC times unanswered
        self._half: list[dict] = [{}, {}]  # SYNC time -> counts, per axis, until both are in
        self._heartbeats = HeartbeatWatch()
        self._fault: str | None = None
        self._quick_stopped = False
        self._readings = 0
        self._answered = threading.Event()  # OPEN_SYNCS readings arrived
        self._last_angles = (0.0, 0.0)
        self._running = threading.Event()
        self._thread: threading.Thread | None = None

    # --- Stand API ---

    def open(self) -> None:
        self.network = open_network(self._bus_factory, self.name)
        try:
            self._configure()
        except (SdoError, ProtocolError, DeviceError) as exc:
            self.close()
            if isinstance(exc, DeviceError):
                raise
            raise DeviceTimeout(f"{self.name}: configuring the drives failed: {exc}") from None

    def close(self) -> None:
        if self.network is None:
            return
        if self._thread is not None:
            self._running.clear()
            self._thread.join(timeout=2.0)
            self._thread = None
            self._send_all(p.CW_QUICK_STOP, quiet=True)
            for drive in self._drives:
                drive.nmt.send_command(0x80)  # back to pre-operational: no more PDOs
        self._angles.expect(False)
        network, self.network = self.network, None
        close_network(network)

    def move_to(self, lambda1_rad: float, lambda2_rad: float) -> None:
        if problems := self.limits.position_violations(lambda1_rad, lambda2_rad):
            raise LimitError("; ".join(problems))
        self._ready_to_move()
        self._timeline.move_to(self.clock.now(), (lambda1_rad, lambda2_rad), self.limits)

    def run_trajectory(self, trajectory: Trajectory) -> None:
        if problems := self.limits.violations(trajectory):
            raise LimitError(f"{self.name}: the stand cannot run this trajectory: {'; '.join(problems)}")
        self._ready_to_move()
        self._timeline.start_trajectory(self.clock.now(), trajectory, self.limits)

    def stop(self) -> None:
        """Quick stop of both drives, and the set-points hold where the stand is."""
        if self._timeline is not None:
            self._timeline.stop(self.clock.now())
        if self.network is not None:
            self._send_all(p.CW_QUICK_STOP, quiet=True)
            self._quick_stopped = True

    def status(self) -> StandStatus:
        error = self._angles.error
        if isinstance(error, DeviceDisconnected):
            raise error
        if self._fault is not None:
            return StandStatus(StandState.FAULT, self._last_angles, self._fault)
        state = self._timeline.state(self.clock.now()) if self._timeline is not None else StandState.IDLE
        return StandStatus(state, self._last_angles)

    def read_angles(self) -> AngleBlock:
        taken = self._angles.take(self.timeout_s)  # stamped with the host's SYNCs: no clock of its own
        return AngleBlock(taken.t, taken.rows, taken.lost)

    def clear_fault(self) -> None:
        """Fault reset and enable again, from where the stand stands."""
        self._timeline.stop(self.clock.now())
        self._send_all(p.CW_FAULT_RESET)
        for word in p.ENABLE_SEQUENCE:
            self._send_all(word)
        self._fault, self._quick_stopped = None, False
        self._angles.clear_error()

    # --- set-up ---

    def _configure(self) -> None:
        period_us = round(1e6 / self.sync_hz)
        axes, counts, start = [], [], []
        for axis, (node_id, eds) in enumerate(zip(self.nodes, self.eds)):
            drive = canopen.RemoteNode(node_id, eds)
            drive.sdo.RESPONSE_TIMEOUT = self.timeout_s
            self.network.add_node(drive)
            self._drives.append(drive)
            drive.nmt.send_command(0x80)  # pre-operational: configuration by SDO
            sdo = drive.sdo
            if axis == 0:
                self.info = DeviceInfo("stand", PLUGIN, f"product 0x{sdo[p.OD_IDENTITY][2].raw:08X}",
                                       str(sdo[p.OD_IDENTITY][4].raw), f"revision {sdo[p.OD_IDENTITY][3].raw}")
            counts.append(p.counts_per_turn(sdo[p.OD_ENCODER_RESOLUTION][1].raw, sdo[p.OD_ENCODER_RESOLUTION][2].raw))
            axes.append(p.AxisLimits(sdo[p.OD_MAX_PROFILE_VELOCITY].raw, sdo[p.OD_MAX_ACCELERATION].raw,
                                     sdo[p.OD_SOFTWARE_LIMIT][1].raw, sdo[p.OD_SOFTWARE_LIMIT][2].raw))
            sdo[p.OD_CYCLE_PERIOD].raw = period_us
            sdo[p.OD_PRODUCER_HEARTBEAT].raw = HEARTBEAT_MS
            sdo[p.OD_TPDO1_COMM][2].raw = 1  # on every SYNC
            sdo[p.OD_MODE].raw = p.MODE_CYCLIC_SYNC_POSITION
            position = sdo[p.OD_POSITION_ACTUAL].raw
            sdo[p.OD_TARGET_POSITION].raw = position  # enable where it stands: no jump
            start.append(float(p.to_rad(position, counts[-1])))
            for word in (p.CW_FAULT_RESET, *p.ENABLE_SEQUENCE):
                sdo[p.OD_CONTROLWORD].raw = word
            state = p.drive_state(sdo[p.OD_STATUSWORD].raw)
            if state != "operation enabled":
                raise DeviceError(f"{self.name}: the lambda{axis + 1} drive (node {node_id}) is in '{state}' "
                                  "after the enable sequence")
        self._counts = (counts[0], counts[1])
        self.limits = p.stand_limits((axes[0], axes[1]), self._counts)
        self._last_angles = (start[0], start[1])
        for axis, drive in enumerate(self._drives):
            self._heartbeats.watch(drive)
            drive.emcy.add_callback(lambda emcy, axis=axis: self._on_emcy(axis, emcy))
            self.network.subscribe(p.TPDO1 + drive.id, lambda cob, data, ts, axis=axis: self._on_tpdo(axis, data))
        self._timeline = StandTimeline(self.clock.now(), self._last_angles)
        for drive in self._drives:
            drive.nmt.send_command(0x01)  # NMT start: PDOs flow
        self._angles.expect(True)
        self._running.set()
        self._thread = threading.Thread(target=self._sync_loop, name=f"{self.name} SYNC", daemon=True)
        self._thread.start()
        if not self._answered.wait(self.timeout_s + OPEN_SYNCS / self.sync_hz):
            raise DeviceTimeout(f"{self.name}: the drives answer no SYNC with their TPDO1 (nodes "
                                f"{self.nodes[0]}, {self.nodes[1]})")

    # --- the SYNC producer ---

    def _sync_loop(self) -> None:
        period = 1.0 / self.sync_hz
        next_t, counter = self.clock.now(), 0
        while self._running.is_set():
            now = self.clock.now()
            if now < next_t:
                time.sleep(SYNC_IDLE_S)
                continue
            if now - next_t > 10 * period:  # the thread stalled: skip what is past (counted lost)
                next_t += np.floor((now - next_t) / period) * period
            self._check_heartbeats()
            try:
                targets = self._timeline.position(next_t + period)
                for drive, angle, counts in zip(self._drives, targets, self._counts):
                    setpoint = p.Setpoint(p.to_counts(angle, counts), p.stamp_us(next_t + period))
                    self.network.send_message(p.RPDO1 + drive.id, p.encode_rpdo(setpoint))
                counter += 1
                with self._lock:
                    for pending in self._pending:
                        pending.append(next_t)
                self.network.send_message(p.SYNC_ID, p.encode_sync(counter))
            except (can.CanError, OSError, ProtocolError) as exc:
                self._halt(DeviceDisconnected(f"{self.name}: sending on the CAN bus failed ({exc})"))
                return
            next_t += period

    def _check_heartbeats(self) -> None:
        silent = self._heartbeats.silent(self.timeout_s)
        if silent and self._fault is None:
            axis = self.nodes.index(silent[0])
            self._halt(DeviceTimeout(f"{self.name}: heartbeat of the lambda{axis + 1} drive (node "
                                     f"{self.nodes[axis]}) lost for more than {self.timeout_s:g} s: both axes "
                                     "quick-stopped"))

    # --- what the drives send (the notifier's thread) ---

    def _on_emcy(self, axis: int, emcy) -> None:
        if emcy.code == 0:
            return  # error reset
        text = Emergency(emcy.code, emcy.register, bytes(emcy.data)).text()
        self._halt(DeviceError(f"{self.name}: the lambda{axis + 1} drive (node {self.nodes[axis]}) sent {text}: "
                               "both axes quick-stopped"))

    def _on_tpdo(self, axis: int, data: bytes) -> None:
        try:
            sample = p.decode_tpdo(data)
        except ProtocolError as exc:
            self._halt(ProtocolError(f"{self.name}: lambda{axis + 1} drive: {exc}"))
            return
        if problem := p.statusword_problem(sample.statusword):
            self._halt(DeviceError(f"{self.name}: the lambda{axis + 1} drive (node {self.nodes[axis]}) reports "
                                   f"{problem} (statusword 0x{sample.statusword:04X}): both axes quick-stopped"))
        with self._lock:
            if not self._pending[axis]:
                return  # an answer to a SYNC of before open(): not ours
            t = self._pending[axis].popleft()
            self._half[axis][t] = sample.position_counts
            if t not in self._half[1 - axis]:
                return
            counts = (self._half[0].pop(t), self._half[1].pop(t))
            lost = 0
            for half in self._half:  # a SYNC one drive never answered is lost
                stale = [s for s in half if s < t]
                lost += len(stale)
                for s in stale:
                    del half[s]
        angles = (float(p.to_rad(counts[0], self._counts[0])), float(p.to_rad(counts[1], self._counts[1])))
        self._last_angles = angles
        self._angles.append(t, angles, lost)
        self._readings += 1
        if self._readings >= OPEN_SYNCS:
            self._answered.set()

    def _halt(self, error: DeviceError) -> None:
        """Both drives quick-stopped, the set-points held, the stream ended with the error."""
        first = self._fault is None
        if first:
            self._fault = str(error)
            log.warning("%s", error)
        self._timeline.stop(self.clock.now())
        self._angles.fail(error)
        if first:  # an SDO waits for the notifier's thread, which may be this one: from another
            threading.Thread(target=self._send_all, args=(p.CW_QUICK_STOP, True), daemon=True).start()

    def _send_all(self, controlword: int, quiet: bool = False) -> None:
        """The controlword to both drives, by SDO; quiet: a failure is logged, not raised."""
        for drive in self._drives:
            try:
                drive.sdo[p.OD_CONTROLWORD].raw = controlword
            except (SdoError, can.CanError, OSError, AttributeError) as exc:  # AttributeError: closed meanwhile
                if not quiet:
                    raise DeviceError(f"{self.name}: controlword 0x{controlword:04X} to node {drive.id} "
                                      f"failed: {exc}") from None
                log.warning("%s: controlword 0x%04X to node %d failed: %s", self.name, controlword, drive.id, exc)

    def _ready_to_move(self) -> None:
        """Refuses in a fault; after a quick stop, enables the drives again where they hold."""
        if self._fault is not None:
            raise DeviceError(f"{self.name}: fault active ({self._fault}); clear it first")
        if self._quick_stopped:
            for word in p.ENABLE_SEQUENCE:
                self._send_all(word)
            self._quick_stopped = False

