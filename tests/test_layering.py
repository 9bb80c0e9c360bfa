"""The arrows point one way: the estimator never imports Qt or a plugin, plugins never the GUI."""
import subprocess
import sys

CHECK = """
import importlib, pkgutil, sys
import {package}
for info in pkgutil.walk_packages({package}.__path__, "{package}."):
    importlib.import_module(info.name)
bad = sorted(m for m in sys.modules if m in {forbidden!r} or m.startswith(tuple(f + "." for f in {forbidden!r})))
print(",".join(bad))
"""


def _forbidden_imports(package, forbidden):
    code = CHECK.format(package=package, forbidden=set(forbidden))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return done.stdout.strip()


def test_estimator_imports_no_qt_no_plugin_and_no_app():
    forbidden = ["PySide6", "pyqtgraph", "shiboken6", "triadcal.plugins", "triadcal.app"]
    assert _forbidden_imports("triadcal.estimator", forbidden) == ""


def test_plugins_import_no_qt_and_no_app():
    assert _forbidden_imports("triadcal.plugins", ["PySide6", "pyqtgraph", "shiboken6", "triadcal.app"]) == ""
