"""What every device kind's conformance suite checks: the plugin's registration through its
hook and its entry point, its settings schema, and the device's DeviceInfo.

A suite is a class whose test_* methods pytest collects in a subclass (named Test...)
that says which plugin and device to check and defines the fixture `connection`:

    class TestMyModule(ModuleConformance):
        plugin_name = "acme"               # the entry-point name, as DeviceInfo.plugin
        plugin = acme_triadcal.plugin      # what that entry point loads
        device_name = "acme-adc"           # the name its hook registers

        @pytest.fixture
        def connection(self, pty_link):
            ...                            # start an emulator on the link
            yield Connection(self.create(context, url=pty_link.url), context, drop_link=...)
"""
from __future__ import annotations

import json
import re
from importlib import metadata
from typing import ClassVar

import numpy as np
import pytest

from triadcal.plugins.api import (
    AccelerometerModule,
    Device,
    DeviceContext,
    DeviceDisconnected,
    DeviceKindName,
    LevelInput,
    ManualClock,
    SettingsError,
    Stand,
)
from triadcal.plugins.hookspecs import ENTRY_POINT_GROUP
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.registry import DeviceKind

from .harness import Connection, read_until_error

INTERFACES = {"stand": Stand, "module": AccelerometerModule, "level": LevelInput}


class Conformance:
    """The checks of every kind; a subclass sets plugin_name (the entry-point name, as
    DeviceInfo.plugin), plugin (the object that entry point loads) and device_name (the
    name its hook registers), and defines the fixture `connection`."""

    kind: ClassVar[DeviceKindName]
    plugin_name: ClassVar[str]
    plugin: ClassVar[object]
    device_name: ClassVar[str]

    @pytest.fixture
    def connection(self) -> Connection:
        pytest.fail(f"{type(self).__name__} must define the fixture `connection`, returning (or yielding) "
                    "a triadcal.plugins.testing.Connection with the device under test")

    @pytest.fixture
    def device(self, connection: Connection):
        """The device under test, opened (a level has nothing to open) and closed afterwards."""
        under_test = connection.device
        if isinstance(under_test, LevelInput):
            yield under_test
            return
        under_test.open()
        try:
            yield under_test
        finally:
            under_test.close()

    def registered(self) -> DeviceKind:
        """The device as the plugin's hook registers it, on a plugin manager of this plugin alone."""
        plugins = load_plugins(discover=False, extra={self.plugin_name: self.plugin}, disabled=())
        status = plugins.status(self.plugin_name)
        assert status.loaded, f"the plugin {self.plugin_name} did not load: {status.status}"
        return plugins.registry.get(self.kind, self.device_name)

    def create(self, context: DeviceContext, **settings) -> Device:
        """The device from the plugin's factory, with these settings over its defaults."""
        return self.registered().create(context, **settings)

    def test_the_hook_registers_the_device_with_a_description_and_json_settings(self):
        kind = self.registered()
        assert kind.plugin == self.plugin_name and kind.description, "register the device with a description"
        assert all(isinstance(name, str) for name in kind.settings)
        json.dumps(kind.settings)  # profiles and recordings store the settings as JSON

    def test_the_entry_point_loads_this_plugin(self):
        found = [ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name == self.plugin_name]
        assert found, (f"no entry point '{self.plugin_name}' in group {ENTRY_POINT_GROUP}: is the distribution "
                       f"installed (pip install -e .), with [project.entry-points.\"{ENTRY_POINT_GROUP}\"]?")
        assert found[0].load() is self.plugin

    def test_an_unknown_setting_is_rejected_naming_the_settings_it_takes(self):
        kind = self.registered()
        with pytest.raises(SettingsError) as raised:
            kind.create(DeviceContext(clock=ManualClock(), instant=True), no_such_setting=1)
        message = str(raised.value)
        assert "no_such_setting" in message and all(name in message for name in kind.settings), message

    def test_it_implements_the_interface_and_its_info_names_kind_and_plugin(self, device):
        assert isinstance(device, INTERFACES[self.kind])
        assert (device.info.kind, device.info.plugin) == (self.kind, self.plugin_name)


class StreamConformance(Conformance):
    """What a stand's and a module's streams share. Override what your device states:

    clock_tolerance_s: how far a reading's stamp may lie from the context clock (a wire
        driver maps the device's clock with the offset of its first reading, whose latency
        it keeps).
    link_lost: what a read raises once the link is dropped (DeviceTimeout for a bus on
        which a lost device just falls silent); link_lost_match: a regular expression its
        message must match, if given.
    """

    clock_tolerance_s = 1.0
    link_lost: type[Exception] = DeviceDisconnected
    link_lost_match: str | None = None

    def check_stamps(self, connection: Connection, t: np.ndarray) -> None:
        assert np.all(np.isfinite(t)) and np.all(np.diff(t) > 0), "time stamps must increase"
        offset = t[-1] - connection.context.clock.now()
        assert abs(offset) <= self.clock_tolerance_s, f"the latest stamp is {offset:+.3f} s off the context clock"

    def check_link_lost(self, connection: Connection, device, read) -> None:
        """Drops the link under a flowing stream: read() ends with link_lost, and close() still works."""
        connection.drop_link()
        error = read_until_error(read, connection.timeout_s, connection.poll_s)
        assert isinstance(error, self.link_lost), f"expected {self.link_lost.__name__}, got {error!r}"
        if self.link_lost_match is not None:
            assert re.search(self.link_lost_match, str(error)), str(error)
        device.close()  # closing after a lost link does not raise
