"""triadcal's device plugins and the API a third-party plugin is written against.

    from triadcal.plugins import hookimpl     # marks the plugin's triadcal_register_devices
    from triadcal.plugins.api import ...      # the device classes, blocks, errors, clocks, settings
    triadcal.plugins.testing                  # the conformance suite, for the plugin's tests only

Importing this package imports pluggy (and triadcal, for its one import root) and nothing else,
so that loading an entry point stays cheap; the built-in plugins' packages import nothing either.
"""
from triadcal import require_import_root

from .hookspecs import hookimpl

require_import_root(__name__)

__all__ = ["hookimpl"]
