"""Start emulators on one shared rig: what `triadcal emulate` and the tests both use."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from triadcal.estimator.simulate import SimulationConfig
from triadcal.plugins.api import StandLimits

from .links import PortLink, PtyLink, TcpLink
from .rig import DEFAULT_LIMITS, EmulatedRig, EmulatorHost, SimClock

DEVICES = ("stand-serial", "stand-can", "stand-canopen", "module-serial")
STANDS = {"stand-serial", "stand-can", "stand-canopen"}


@dataclass
class Served:
    rig: EmulatedRig
    host: EmulatorHost
    emulators: dict = field(default_factory=dict)  # device name -> emulator
    addresses: dict = field(default_factory=dict)  # device name -> what its driver opens

    def close(self) -> None:
        self.host.close()

    def __enter__(self) -> Served:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def serve(devices, config: SimulationConfig, rng: np.random.Generator, *, link: str = "tcp",
          clock: SimClock | None = None, limits: StandLimits = DEFAULT_LIMITS, port: int = 0,
          pty_symlinks=(), serial_ports=(), can_bus: Callable | None = None, can_node: int = 0x10) -> Served:
    """Emulators for `devices` (names of DEVICES, at most one stand) on one rig, polled by a
    started EmulatorHost. Serial devices get a TcpLink (link "tcp", from `port`, 0: chosen
    by the OS), a PtyLink ("pty") or the next of `serial_ports` ("serial": (url, peer)
    pairs); stand-can and stand-canopen (its drives at nodes 0x21, 0x22) get the bus `can_bus()` returns."""
    unknown = set(devices) - set(DEVICES)
    if unknown or len(set(devices)) != len(devices) or len(STANDS & set(devices)) > 1:
        raise ValueError(f"devices must be distinct names of {', '.join(DEVICES)} with at most one stand, "
                         f"got {', '.join(devices)}")
    rig = EmulatedRig(config, rng, limits=limits, clock=clock)
    emulators, addresses, symlinks, ports = {}, {}, iter(pty_symlinks), iter(serial_ports)
    try:
        for device in devices:
            if device in ("stand-can", "stand-canopen"):
                if can_bus is None:
                    raise ValueError(f"{device} needs a CAN bus (can_bus)")
                if device == "stand-can":
                    from triadcal.plugins.stand_can.emulator import StandCanEmulator
                    emulators[device] = StandCanEmulator(rig, can_bus(), node=can_node)
                    addresses[device] = f"node 0x{can_node:02X}"
                else:
                    from triadcal.plugins.stand_canopen.emulator import StandCanopenEmulator
                    emulators[device] = StandCanopenEmulator(rig, can_bus())
                    addresses[device] = "nodes 0x21, 0x22"
                continue
            if link == "serial":
                url, peer = next(ports, (None, None))
                if url is None:
                    raise ValueError(f"link 'serial' needs a serial port for {device}")
                byte_link = PortLink(url, peer)
            else:
                byte_link = TcpLink(port=port) if link == "tcp" else PtyLink(next(symlinks, None))
            port = port + 1 if port else 0
            if device == "stand-serial":
                from triadcal.plugins.stand_serial.emulator import StandSerialEmulator
                emulators[device] = StandSerialEmulator(rig, byte_link)
            else:
                from triadcal.plugins.module_serial.emulator import ModuleSerialEmulator
                emulators[device] = ModuleSerialEmulator(rig, byte_link)
            addresses[device] = byte_link.url
    except Exception:
        for emulator in emulators.values():
            emulator.close()
        raise
    host = EmulatorHost(rig, list(emulators.values())).start()
    return Served(rig, host, emulators, addresses)
