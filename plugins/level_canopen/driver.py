"""The CANopen inclinometer: a CiA 410 device through the `canopen` library on a python-can
bus, read as the extra step's LevelInput (docs/protocols/level-canopen.md).

Each read_level() opens the bus and reads the device's identity and resolution (0x6000) by
SDO, sets its heartbeat and TPDO1's event timer, starts it with NMT, averages the slope of
one axis over `settle_s` of the device's samples, puts it back to pre-operational and
closes the bus: a level is read once per run, and the bus is free in between.

A lost heartbeat, an EMCY or a malformed TPDO ends the reading with one line saying what.
"""
from __future__ import annotations

import math
import queue
import time
from collections.abc import Callable

import can
import canopen
import numpy as np
from canopen.sdo.exceptions import SdoError

from triadcal.estimator.model import LevelCheck
from triadcal.plugins.api import DeviceError, DeviceInfo, DeviceTimeout, LevelInput, ProtocolError
from triadcal.plugins.canopen_bus import HeartbeatWatch, close_network, eds_path, open_network
from triadcal.plugins.canopen_protocol import Emergency, check_node

from . import protocol as p

PLUGIN = "level_canopen"
EDS = "cia410_inclinometer.eds"  # the generic inclinometer's, in resources/eds
HEARTBEAT_MS = 100
WAIT_S = 0.05  # real seconds between two looks at the heartbeats while samples arrive
# A device whose heartbeat goes on but whose TPDO1 stops is misconfigured; twice the timeout
# lets a device that falls silent altogether be named by its lost heartbeat, always.
SILENT_TPDO_TIMEOUTS = 2


class CanopenLevel(LevelInput):
    def __init__(self, bus_factory: Callable[[], can.BusABC], *, node: int = 0x30, eds: str = "",
                 axis: str = "lateral", sign: float = 1.0, zero_arcmin: float = 0.0, settle_s: float = 2.0,
                 rate_hz: float = 50.0, sigma_arcmin: float = 0.5, timeout_s: float = 1.0,
                 name: str = "level-canopen"):
        self._bus_factory, self.name = bus_factory, name
        self.node, self.eds = check_node(node), eds_path(eds, EDS)  # empty: the generic one
        self.axis, self.sign, self.zero_arcmin = axis, float(sign), float(zero_arcmin)
        self.settle_s, self.rate_hz, self.sigma_arcmin = float(settle_s), float(rate_hz), float(sigma_arcmin)
        self.timeout_s = float(timeout_s)
        self.info = DeviceInfo("level", PLUGIN)

    def read_level(self) -> LevelCheck:
        network = open_network(self._bus_factory, self.name)
        try:
            device = canopen.RemoteNode(self.node, self.eds)
            device.sdo.RESPONSE_TIMEOUT = self.timeout_s
            network.add_node(device)
            try:
                resolution = self._configure(device)
                steps = self._collect(network, device)
            except SdoError as exc:
                raise DeviceTimeout(f"{self.name}: the inclinometer (node {self.node}) does not answer by SDO: "
                                    f"{exc}") from None
            finally:
                device.nmt.send_command(0x80)  # pre-operational: no more TPDOs
        finally:
            close_network(network)
        return self._average(steps, resolution)

    def _configure(self, device: canopen.RemoteNode) -> float:
        device.nmt.send_command(0x80)  # pre-operational: configuration by SDO
        sdo = device.sdo
        identity = sdo[p.OD_IDENTITY]
        self.info = DeviceInfo("level", PLUGIN, f"product 0x{identity[2].raw:08X}", str(identity[4].raw),
                               f"revision {identity[3].raw}")
        try:
            resolution = p.resolution_deg(sdo[p.OD_RESOLUTION].raw)
        except ProtocolError as exc:
            raise ProtocolError(f"{self.name}: {exc}") from None
        sdo[p.OD_PRODUCER_HEARTBEAT].raw = HEARTBEAT_MS
        sdo[p.OD_TPDO1_COMM][2].raw = p.TRANSMISSION_EVENT
        sdo[p.OD_TPDO1_COMM][5].raw = max(1, round(1000 / self.rate_hz))
        return resolution

    def _collect(self, network: canopen.Network, device: canopen.RemoteNode) -> np.ndarray:
        """The chosen axis's slopes (steps) of settle_s of samples; what ends it early is raised."""
        arrived: queue.Queue = queue.Queue()
        heartbeats = HeartbeatWatch()
        heartbeats.watch(device)
        device.emcy.add_callback(lambda emcy: arrived.put(self._emcy_error(emcy)) if emcy.code else None)
        network.subscribe(p.TPDO1 + self.node, lambda cob, data, ts: arrived.put(bytes(data)))
        device.nmt.send_command(0x01)  # NMT start: TPDO1 flows
        wanted = max(2, math.ceil(self.settle_s * self.rate_hz))
        steps: list[int] = []
        last_sample = time.monotonic()
        while len(steps) < wanted:
            if heartbeats.silent(self.timeout_s):
                raise DeviceTimeout(f"{self.name}: heartbeat of the inclinometer (node {self.node}) lost for more "
                                    f"than {self.timeout_s:g} s")
            if time.monotonic() - last_sample > SILENT_TPDO_TIMEOUTS * self.timeout_s:
                raise DeviceTimeout(f"{self.name}: no slope (TPDO1) from the inclinometer (node {self.node}) for "
                                    f"{SILENT_TPDO_TIMEOUTS * self.timeout_s:g} s")
            try:
                item = arrived.get(timeout=WAIT_S)
            except queue.Empty:
                continue
            if isinstance(item, DeviceError):
                raise item
            try:
                steps.append(p.decode_slopes(item).along(self.axis))
            except ProtocolError as exc:
                raise ProtocolError(f"{self.name}: {exc}") from None
            last_sample = time.monotonic()
        return np.asarray(steps, dtype=float)

    def _emcy_error(self, emcy) -> DeviceError:
        text = Emergency(emcy.code, emcy.register, bytes(emcy.data)).text()
        return DeviceError(f"{self.name}: the inclinometer (node {self.node}) sent {text}")

    def _average(self, steps: np.ndarray, resolution_deg: float) -> LevelCheck:
        """The mean slope as dpsi - dlambda2; its sigma: the instrument's, the mean's scatter and
        the resolution's quantum (which averaging a steady slope does not shrink)."""
        arcmin = steps * resolution_deg * 60.0
        value = self.sign * float(arcmin.mean()) - self.zero_arcmin
        scatter = float(arcmin.std(ddof=1)) / math.sqrt(len(arcmin))
        quantum = resolution_deg * 60.0 / math.sqrt(12.0)
        return LevelCheck(value, math.sqrt(self.sigma_arcmin**2 + scatter**2 + quantum**2))
