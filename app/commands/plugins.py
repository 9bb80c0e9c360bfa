"""`triadcal plugins`: each plugin with its device kinds, version and status."""
from __future__ import annotations

import argparse
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from triadcal.plugins.manager import PluginStatus


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("List the plugins of entry-point group triadcal.plugins (built-in and "
                     "third-party): name, device kinds, version and status (loaded, "
                     "failed: reason, disabled). TRIADCAL_DISABLE_PLUGINS=a,b disables plugins.")
    p.set_defaults(func=run)


def format_table(statuses: Iterable[PluginStatus]) -> str:
    rows = [("NAME", "KIND", "VERSION", "STATUS", "DEVICES")]
    rows += [(s.name, ", ".join(s.kinds) or "-", s.version or "-", s.status, " ".join(s.devices) or "-")
             for s in statuses]
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(r[:4], widths)) + "  " + r[4]
                     for r in rows).rstrip()


def run(args: argparse.Namespace) -> int:
    from triadcal.plugins.manager import load_plugins

    plugins = load_plugins()
    if not plugins.statuses:
        print("no plugins found in entry-point group triadcal.plugins (is triadcal installed?)")
        return 0
    print(format_table(plugins.statuses))
    return 0
