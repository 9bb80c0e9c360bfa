"""The conformance kit (triadcal.plugins.testing) run on the wire-protocol devices, built
through their plugins' hook and driven against their emulators over TCP, a pty and the
python-can virtual bus."""
import numpy as np
import pytest

import triadcal.plugins.level_canopen.plugin
import triadcal.plugins.module_mavlink.plugin
import triadcal.plugins.module_serial.plugin
import triadcal.plugins.stand_can.plugin
import triadcal.plugins.stand_canopen.plugin
import triadcal.plugins.stand_serial.plugin
from triadcal.plugins.api import DeviceContext, DeviceDisconnected, DeviceTimeout
from triadcal.plugins.can_bus import open_bus
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import ON_CAN, serve
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.testing import Connection, LevelConformance, ModuleConformance, StandConformance

PLUGINS = {"stand_serial": triadcal.plugins.stand_serial.plugin, "stand_can": triadcal.plugins.stand_can.plugin,
           "stand_canopen": triadcal.plugins.stand_canopen.plugin,
           "module_serial": triadcal.plugins.module_serial.plugin,
           "level_canopen": triadcal.plugins.level_canopen.plugin,
           "module_mavlink": triadcal.plugins.module_mavlink.plugin}
TIME_SCALE = 5.0  # simulated seconds per second
TIMEOUT_S = 0.5  # the drivers' own (real) timeout


class Emulated:
    """A connection to the device's emulator on a SimClock, the context's clock too."""

    link = "tcp"
    clock_tolerance_s = 2.0  # the first reading's latency on a loaded machine, times TIME_SCALE

    @pytest.fixture
    def connection(self, rig_config, can_channel):
        clock = SimClock(TIME_SCALE)
        with serve([self.emulated], rig_config(), np.random.default_rng(0), link=self.link, clock=clock,
                   can_bus=lambda: open_bus("virtual", can_channel)) as served:
            context = DeviceContext(clock=clock)
            where = {"interface": "virtual", "channel": can_channel} if self.emulated in ON_CAN \
                else {"url": served.addresses[self.emulated]}
            emulator = served.emulators[self.emulated]
            yield Connection(self.create(context, timeout_s=TIMEOUT_S, **where), context,
                             drop_link=self.dropper(emulator), poll_s=0.01)

    def dropper(self, emulator):
        return emulator.disconnect


class TestStandSerialOverTcp(Emulated, StandConformance):
    plugin_name, plugin, device_name, emulated = "stand_serial", PLUGINS["stand_serial"], "stand-serial", \
        "stand-serial"


class TestStandSerialOverPty(TestStandSerialOverTcp):
    link = "pty"


class TestStandCan(Emulated, StandConformance):
    plugin_name, plugin, device_name, emulated = "stand_can", PLUGINS["stand_can"], "stand-can", "stand-can"
    link_lost = DeviceTimeout  # a CAN node whose link is gone just falls silent

    def dropper(self, emulator):
        return lambda: setattr(emulator, "mute", True)


class TestStandCanopen(Emulated, StandConformance):
    plugin_name, plugin, device_name, emulated = "stand_canopen", PLUGINS["stand_canopen"], "stand-canopen", \
        "stand-canopen"
    # Drives whose link is gone fall silent together: whichever heartbeat the watchdog misses
    # first is named.
    link_lost = DeviceTimeout
    link_lost_match = "heartbeat of the lambda[12] drive .* lost"


class TestModuleSerialOverTcp(Emulated, ModuleConformance):
    plugin_name, plugin, device_name, emulated = "module_serial", PLUGINS["module_serial"], "module-serial", \
        "module-serial"
    link_lost_match = "module-serial: the link to .* is gone"


class TestModuleSerialOverPty(TestModuleSerialOverTcp):
    link = "pty"


class TestLevelCanopen(Emulated, LevelConformance):
    plugin_name, plugin, device_name, emulated = "level_canopen", PLUGINS["level_canopen"], "level-canopen", \
        "level-canopen"


class TestModuleMavlinkOverUdp(Emulated, ModuleConformance):
    plugin_name, plugin, device_name, emulated = "module_mavlink", PLUGINS["module_mavlink"], "mavlink", \
        "module-mavlink"
    link = "udp"
    link_lost = DeviceTimeout  # a UDP peer that is gone just falls silent


class TestModuleMavlinkOverPty(TestModuleMavlinkOverUdp):
    link = "pty"
    link_lost = DeviceDisconnected
    link_lost_match = "mavlink: the link to .* is gone"


def test_the_kit_runs_on_every_wire_device_and_each_takes_a_timeout():
    registry = load_plugins(discover=False, extra=PLUGINS).registry
    suites = [TestStandSerialOverTcp, TestStandCan, TestStandCanopen, TestModuleSerialOverTcp, TestLevelCanopen,
              TestModuleMavlinkOverUdp]
    assert sorted((s.kind, s.device_name) for s in suites) == sorted((k.kind, k.name) for k in registry.all())
    assert all("timeout_s" in kind.settings for kind in registry.all())
