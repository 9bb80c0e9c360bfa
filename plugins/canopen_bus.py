"""What the CANopen devices share (the stand's CiA 402 drives, the CiA 410 inclinometer):
a `canopen.Network` on an injected python-can bus, the EDS files triadcal ships, and the
heartbeat consumer's watch of the nodes a device depends on.

Heartbeats are watched on the host's monotonic clock: a real wait on a real bus,
whatever pace the context's clock runs at.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

import can
import canopen

from .api import DeviceDisconnected


def open_network(bus_factory: Callable[[], can.BusABC], device: str) -> canopen.Network:
    """The bus from its factory, in a canopen Network whose notifier dispatches what arrives."""
    try:
        bus = bus_factory()
    except (can.CanError, ImportError, NotImplementedError, OSError, ValueError) as exc:
        raise DeviceDisconnected(f"{device}: cannot open the CAN bus: {exc}") from None
    network = canopen.Network(bus)
    network.notifier = can.Notifier(bus, network.listeners, 0.05)
    return network


def close_network(network: canopen.Network) -> None:
    network.notifier.stop(0.5)
    network.bus.shutdown()


def eds_path(setting: str, shipped: str) -> str:
    """The EDS a setting names; empty: the generic one triadcal ships as resources/eds/<shipped>."""
    if setting:
        if not Path(setting).is_file():
            raise ValueError(f"EDS file {setting!r} not found")
        return setting
    return str(files("triadcal.resources") / "eds" / shipped)


class HeartbeatWatch:
    """The last heartbeat heard from each watched node, and which fell silent."""

    def __init__(self, now: Callable[[], float] = time.monotonic):
        self._now = now
        self._heard: dict[int, float] = {}
        self._lock = threading.Lock()

    def watch(self, node: canopen.RemoteNode) -> None:
        """From now on; the node's heartbeats (any NMT state) keep it alive."""
        self._beat(node.id)
        node.nmt.add_heartbeat_callback(lambda state, node_id=node.id: self._beat(node_id))

    def silent(self, timeout_s: float) -> list[int]:
        """The node ids not heard for more than timeout_s, in the order they were watched."""
        now = self._now()
        with self._lock:
            return [node_id for node_id, heard in self._heard.items() if now - heard > timeout_s]

    def _beat(self, node_id: int) -> None:
        with self._lock:
            self._heard[node_id] = self._now()
