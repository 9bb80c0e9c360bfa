"""An emulated CiA 410 inclinometer: a `canopen` LocalNode with the generic EDS on a python-can
bus, lying along the platter's y2 axis at the extra step's position, so its slopes are the
shared EmulatedRig's levelling truth: lateral dpsi - dlambda2 (what the extra step reads),
long dtheta (the base's tilt about eta).

Each slope is that truth plus white noise of `noise_arcmin` per sample, in steps of the
resolution 0x6000. While operational it sends TPDO1 every event-timer period (0x1800 sub
5) of the rig's clock; 0x6010 and 0x6020 read by SDO give the same slopes.

Fault knobs, safe from any thread: `inject_emcy(code)` (sent at the next poll),
`disconnect()` (the device falls silent: no heartbeat, no PDO, no SDO).
"""
from __future__ import annotations

import threading

import can
import canopen
import numpy as np

from triadcal.estimator.model import ARCMIN, DEG
from triadcal.plugins.canopen_bus import close_network, eds_path, open_network
from triadcal.plugins.emulation.rig import EmulatedRig, due_samples

from . import protocol as p
from .driver import EDS


class LevelCanopenEmulator:
    def __init__(self, rig: EmulatedRig, bus: can.BusABC, *, node: int = 0x30, noise_arcmin: float | None = None,
                 serial_number: int = 1):
        self.rig = rig
        stand = rig.config.truth.stand
        self.truth_deg = (stand.dtheta / DEG, stand.level_check / DEG)  # (long, lateral)
        self.noise_arcmin = rig.config.imperfections.level_sigma_arcsec / 60.0 if noise_arcmin is None \
            else noise_arcmin
        self._rng = np.random.default_rng(rig.virtual.rng.integers(2**63))  # its own: SDO reads come from the bus
        self.network = open_network(lambda: bus, "emulated level-canopen")
        self.node = canopen.LocalNode(node, eds_path("", EDS))
        self.network.add_node(self.node)
        self.node.sdo[p.OD_IDENTITY][2].raw = 0x0410_0001
        self.node.sdo[p.OD_IDENTITY][4].raw = serial_number
        self.node.add_read_callback(self._on_read)
        self.node.nmt.state = "PRE-OPERATIONAL"  # boot-up
        self._lock = threading.Lock()
        self._pending_emcy: list[int] = []
        self._silent = False
        self._t0: float | None = None  # when TPDO1 started flowing
        self._next = 0

    # --- fault knobs ---

    def inject_emcy(self, code: int = 0x5000) -> None:
        with self._lock:
            self._pending_emcy.append(code)

    def disconnect(self) -> None:
        self._silent = True
        self.node.nmt.stop_heartbeat()
        self.network.unsubscribe(self.node.sdo.rx_cobid)

    # --- the host's polling ---

    def poll(self, now: float) -> None:
        with self._lock:
            pending, self._pending_emcy = self._pending_emcy, []
        for code in pending:
            self.node.emcy.send(code, 0x01)
        if self._silent or self.node.nmt.state != "OPERATIONAL":
            self._t0 = None
            return
        rate_hz = 1000.0 / max(1, self.node.sdo[p.OD_TPDO1_COMM][5].raw)
        if self._t0 is None:
            self._t0, self._next = now, 0
        k, _ = due_samples(self._next, self._t0, rate_hz, now)
        for _ in k:
            self.network.send_message(p.TPDO1 + self.node.id, p.encode_slopes(self._slopes()))
        if len(k):
            self._next = int(k[-1]) + 1

    def close(self) -> None:
        self.node.nmt.stop_heartbeat()
        close_network(self.network)

    # --- the bus ---

    def _slopes(self) -> p.Slopes:
        resolution = p.resolution_deg(self.node.sdo[p.OD_RESOLUTION].raw)
        noise = self._rng.normal(0.0, self.noise_arcmin * ARCMIN / DEG, 2)
        long, lateral = (p.to_steps(truth + dn, resolution) for truth, dn in zip(self.truth_deg, noise))
        return p.Slopes(long, lateral)

    def _on_read(self, index: int, subindex: int, od):
        if index in (p.OD_SLOPE_LONG, p.OD_SLOPE_LATERAL):
            slopes = self._slopes()
            return slopes.long_steps if index == p.OD_SLOPE_LONG else slopes.lateral_steps
        return None
