"""triadcal's conformance suite on the example module: instantly, driver and emulator on
one ManualClock, and through the plugin's factory on real bytes over a pty and a socket."""
import numpy as np
import pytest

from triadcal.estimator.simulate import preset, with_overrides
from triadcal.plugins.api import DeviceContext, ManualClock
from triadcal.plugins.emulation.rig import EmulatedRig, EmulatorHost
from triadcal.plugins.testing import Connection, InstantLink, ModuleConformance
from triadcal.plugins.wire import DeviceTimeSync
from triadcal_example import plugin
from triadcal_example.driver import LineModule
from triadcal_example.emulator import LineModuleEmulator


def rig(clock=None) -> EmulatedRig:
    config = with_overrides(preset("table4-exp1", np.random.default_rng(0)), sample_rate_hz=200.0)
    return EmulatedRig(config, np.random.default_rng(1), clock=clock)


class ExampleModule(ModuleConformance):
    plugin_name, plugin, device_name = "example", plugin, "example-lines"


class TestInstantly(ExampleModule):
    clock_tolerance_s = 0.05  # stamped within a read's chunk of the clock that the reads advance

    @pytest.fixture
    def connection(self):
        clock = ManualClock(1000.0)  # the host's clock, far from the module's own, which starts at 0
        link = InstantLink(clock)
        emulator = LineModuleEmulator(rig(clock), link)
        link.serve(emulator)
        module = LineModule(link.url, open_port=link.open_port, time_sync=DeviceTimeSync(clock))
        return Connection(module, DeviceContext(clock=clock), drop_link=emulator.disconnect)


class TestOnRealBytes(ExampleModule):
    @pytest.fixture(params=["pty_link", "tcp_link"])
    def connection(self, request):
        link = request.getfixturevalue(request.param)
        emulated = rig()  # on a SimClock at real pace, polled by the host's thread
        emulator = LineModuleEmulator(emulated, link)
        with EmulatorHost(emulated, [emulator]):
            context = DeviceContext(clock=emulated.clock)
            yield Connection(self.create(context, url=link.url, timeout_s=0.5), context,
                             drop_link=emulator.disconnect)
