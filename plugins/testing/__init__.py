"""The conformance kit: checks that a device plugin honours the device API, run by the
plugin's own tests with pytest against its emulator.

For tests only: it imports pytest (`pip install triadcal[plugin-dev]`); the application
never imports it.

    from triadcal.plugins.testing import Connection, ModuleConformance

    class TestMyModule(ModuleConformance):      # pytest collects the suite's test_* methods
        plugin_name, plugin, device_name = "acme", acme_triadcal.plugin, "acme-adc"

        @pytest.fixture
        def connection(self, pty_link): ...     # the device under test, on its emulator

StandConformance, ModuleConformance and LevelConformance hold the checks (stand.py,
module.py, level.py, what all share in conformance.py); `Connection` says how a test
reaches the device; `links` holds the fixtures of a pty, a TCP socket and a python-can
virtual channel (`pytest_plugins = ["triadcal.plugins.testing.links"]`); `InstantLink`
runs an emulator and a driver that reads in the caller's thread on a ManualClock.
docs/plugins.md walks through a whole plugin.
"""
import pytest

# Before the submodules are imported: a failed check then shows its values, as in the plugin's own tests.
pytest.register_assert_rewrite(*(f"{__name__}.{module}" for module in
                                 ("conformance", "harness", "level", "links", "module", "stand")))

from .harness import Connection, collect, read_apart, read_until_error, wait_until  # noqa: E402
from .instant import InstantLink  # noqa: E402
from .level import LevelConformance  # noqa: E402
from .module import ModuleConformance  # noqa: E402
from .stand import StandConformance  # noqa: E402

__all__ = ["Connection", "InstantLink", "LevelConformance", "ModuleConformance", "StandConformance", "collect",
           "read_apart", "read_until_error", "wait_until"]
