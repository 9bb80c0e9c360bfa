"""The Plugins tab lists a plugin that failed to load with its reason, never hides it."""
from triadcal.app.gui.plugin_status import PluginStatusList
from triadcal.plugins import hookimpl
from triadcal.plugins.manager import load_plugins


class Interrupting:
    @hookimpl
    def triadcal_register_devices(self, registry):
        raise KeyboardInterrupt


def test_a_plugin_that_failed_is_listed_with_its_reason(qtbot):
    plugins = load_plugins(discover=False, extra={"grabber": Interrupting()})
    tab = PluginStatusList()
    qtbot.addWidget(tab)
    tab.show_statuses(plugins.statuses)
    item = tab.topLevelItem(0)
    assert (tab.topLevelItemCount(), item.text(0), item.text(3)) == (1, "grabber", "failed: KeyboardInterrupt")
    assert item.toolTip(3) == "KeyboardInterrupt"
