"""Start emulators on one shared rig: what `triadcal emulate` and the tests both use."""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from triadcal.estimator.simulate import SimulationConfig
from triadcal.plugins.api import StandLimits

from .links import PortLink, PtyLink, TcpLink, UdpLink
from .rig import DEFAULT_LIMITS, EmulatedRig, EmulatorHost, SimClock
from .timing import LinkTiming

DEVICES = ("stand-serial", "stand-can", "stand-canopen", "module-serial", "module-mavlink", "level-canopen")
STANDS = {"stand-serial", "stand-can", "stand-canopen"}
ON_CAN = {"stand-can", "stand-canopen", "level-canopen"}
TIMED = {"stand-serial", "stand-can", "module-serial"}  # the emulators with a device clock and a link delay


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
          pty_symlinks=(), serial_ports=(), can_bus: Callable | None = None, can_node: int = 0x10,
          mavlink_to: int | None = None, timing: Mapping[str, LinkTiming] | None = None) -> Served:
    """Emulators for `devices` (names of DEVICES, at most one stand) on one rig, polled by a
    started EmulatorHost. Serial devices get a TcpLink (link "tcp", from `port`, 0: chosen
    by the OS), a PtyLink ("pty") or the next of `serial_ports` ("serial": (url, peer)
    pairs); stand-can, stand-canopen (its drives at nodes 0x21, 0x22) and level-canopen (node 0x30)
    each get a bus `can_bus()` returns. module-mavlink speaks MAVLink over UDP on 127.0.0.1 (link
    "udp": its driver opens udpout:127.0.0.1:PORT, or udpin:127.0.0.1:`mavlink_to` when the
    emulator is to send there), TCP (tcp:127.0.0.1:PORT), a pty or a serial port; the
    serial devices speak over any link but UDP. `timing` gives the devices of TIMED their own
    clock and link delay (device name -> LinkTiming); the others, and any left out, are exact."""
    timing = dict(timing or {})
    if set(timing) - TIMED:
        raise ValueError(f"only {', '.join(sorted(TIMED))} take a link timing, got {', '.join(sorted(timing))}")
    unknown = set(devices) - set(DEVICES)
    if unknown or len(set(devices)) != len(devices) or len(STANDS & set(devices)) > 1:
        raise ValueError(f"devices must be distinct names of {', '.join(DEVICES)} with at most one stand, "
                         f"got {', '.join(devices)}")
    rig = EmulatedRig(config, rng, limits=limits, clock=clock)

    def timed(device: str) -> dict:
        if device not in timing:
            return {}
        return {"timing": timing[device], "rng": rng.spawn(1)[0]}  # spawned: the rig's noise stays as it was

    emulators, addresses, symlinks, ports = {}, {}, iter(pty_symlinks), iter(serial_ports)
    try:
        for device in devices:
            if device in ON_CAN:
                if can_bus is None:
                    raise ValueError(f"{device} needs a CAN bus (can_bus)")
                if device == "stand-can":
                    from triadcal.plugins.stand_can.emulator import StandCanEmulator
                    emulators[device] = StandCanEmulator(rig, can_bus(), node=can_node, **timed(device))
                    addresses[device] = f"node 0x{can_node:02X}"
                elif device == "level-canopen":
                    from triadcal.plugins.level_canopen.emulator import LevelCanopenEmulator
                    emulators[device] = LevelCanopenEmulator(rig, can_bus())
                    addresses[device] = "node 0x30"
                else:
                    from triadcal.plugins.stand_canopen.emulator import StandCanopenEmulator
                    emulators[device] = StandCanopenEmulator(rig, can_bus())
                    addresses[device] = "nodes 0x21, 0x22"
                continue
            if link == "udp" and device != "module-mavlink":
                raise ValueError(f"{device} speaks over a pty, tcp or a serial port, not udp")
            if link == "serial":
                url, peer = next(ports, (None, None))
                if url is None:
                    raise ValueError(f"link 'serial' needs a serial port for {device}")
                byte_link = PortLink(url, peer)
            elif link == "udp":
                byte_link = UdpLink(port=port, target=("127.0.0.1", mavlink_to) if mavlink_to else None)
            else:
                byte_link = TcpLink(port=port) if link == "tcp" else PtyLink(next(symlinks, None))
            port = port + 1 if port else 0
            addresses[device] = byte_link.url
            if device == "stand-serial":
                from triadcal.plugins.stand_serial.emulator import StandSerialEmulator
                emulators[device] = StandSerialEmulator(rig, byte_link, **timed(device))
            elif device == "module-mavlink":
                from triadcal.plugins.module_mavlink.emulator import ModuleMavlinkEmulator
                emulators[device] = ModuleMavlinkEmulator(rig, byte_link)
                if isinstance(byte_link, TcpLink):  # pymavlink's name for a TCP client
                    addresses[device] = f"tcp:{byte_link.host}:{byte_link.port}"
            else:
                from triadcal.plugins.module_serial.emulator import ModuleSerialEmulator
                emulators[device] = ModuleSerialEmulator(rig, byte_link, **timed(device))
    except Exception:
        for emulator in emulators.values():
            emulator.close()
        raise
    host = EmulatorHost(rig, list(emulators.values())).start()
    return Served(rig, host, emulators, addresses)
