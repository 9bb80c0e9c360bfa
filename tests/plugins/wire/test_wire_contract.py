"""The interface contract for the wire-protocol devices, built through their plugins' hook
and run against their emulators."""
import numpy as np
import pytest

import triadcal.plugins.module_serial.plugin
import triadcal.plugins.stand_can.plugin
import triadcal.plugins.stand_serial.plugin
from triadcal.plugins.api import AccelerometerModule, AngleBlock, DeviceContext, OutputBlock, Stand, StandLimits, StandStatus
from triadcal.plugins.emulation.rig import SimClock
from triadcal.plugins.emulation.serve import serve
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.stand_can.driver import open_bus

PLUGINS = {"stand_serial": triadcal.plugins.stand_serial.plugin, "stand_can": triadcal.plugins.stand_can.plugin,
           "module_serial": triadcal.plugins.module_serial.plugin}
DEVICES = [("stand", "stand-serial"), ("stand", "stand-can"), ("module", "module-serial")]


@pytest.fixture(scope="module")
def registry():
    return load_plugins(discover=False, extra=PLUGINS).registry


def test_the_hook_registers_every_wire_device(registry):
    assert sorted((k.kind, k.name) for k in registry.all()) == sorted(DEVICES)
    for kind in registry.all():
        assert kind.description and "timeout_s" in kind.settings


@pytest.mark.parametrize("kind,name", DEVICES)
def test_device_honours_the_interface(registry, rig_config, virtual_channel, collect, kind, name):
    clock = SimClock(20.0)
    emulated = [name] if kind == "module" else [name, "module-serial"]
    with serve(emulated, rig_config(), np.random.default_rng(0), clock=clock,
               can_bus=lambda: open_bus("virtual", virtual_channel)) as served:
        settings = {"interface": "virtual", "channel": virtual_channel} if name == "stand-can" \
            else {"url": served.addresses[name]}
        device = registry.get(kind, name).create(DeviceContext(clock=clock), **settings)
        assert isinstance(device, Stand if kind == "stand" else AccelerometerModule)
        device.open()
        try:
            assert device.info.kind == kind and device.info.plugin == registry.get(kind, name).plugin
            if kind == "stand":
                assert isinstance(device.limits, StandLimits) and isinstance(device.status(), StandStatus)
                assert isinstance(device.read_angles(), AngleBlock)
                t, values, _ = collect(device.read_angles, lambda t, v: len(t) > 5)
                assert values.shape == (len(t), 2)
                device.stop()
            else:
                device.start()
                assert isinstance(device.read_outputs(), OutputBlock)
                t, values, _ = collect(device.read_outputs, lambda t, v: len(t) > 5)
                assert values.shape == (len(t), 3) and device.unit == "mV"
                device.stop()
            assert np.all(np.diff(t) > 0)
        finally:
            device.close()
