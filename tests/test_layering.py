"""The arrows point one way: the estimator never imports Qt or a plugin, plugins never the GUI,
and a plugin never another plugin (what plugins share lives in the shared layer, plugins/*.py,
so that each can be removed, disabled or copied as a template on its own)."""
import ast
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLUGINS = ROOT / "plugins"
PACKAGE = "triadcal.plugins"
# The one module of the shared layer that knows plugins: it serves the built-in emulators by their
# device names (for `triadcal emulate` and the tests), importing each only when it is asked for.
EMULATOR_SERVER = "triadcal.plugins.emulation.serve"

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


# --- one plugin never imports another, read from the source with ast ---------------------------
# Static, so that an import inside a function (a plugin's factory imports its driver late) counts
# as much as one at the top.

def module_name(path: Path, root: Path, package: str) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join([package, *(parts[:-1] if parts[-1] == "__init__" else parts)])


def imports(path: Path, root: Path, package: str) -> list[tuple[int, list[str]]]:
    """Each import anywhere in the file: its line and the modules it may name, by absolute name
    (`from X import y` names X, or X.y where y is a module)."""
    module = module_name(path, root, package)
    here = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, [alias.name]) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = ".".join([*here[:len(here) - node.level + 1], node.module or ""]) if node.level else node.module
            base = (base or "").strip(".")
            found.append((node.lineno, [base, *(f"{base}.{alias.name}" for alias in node.names)]))
    return sorted(found)


def registers_devices(path: Path) -> bool:
    return any(isinstance(node, ast.FunctionDef) and node.name == "triadcal_register_devices"
               for node in ast.parse(path.read_text(), str(path)).body)


def plugin_packages(root: Path, package: str) -> set[str]:
    """Each folder of the plugins package that registers devices: one plugin."""
    return {f"{package}.{folder.name}" for folder in root.iterdir()
            if (folder / "__init__.py").is_file() and any(map(registers_devices, folder.rglob("*.py")))}


def _owner(module: str, plugins: set[str]) -> str | None:
    return next((plugin for plugin in plugins if module == plugin or module.startswith(plugin + ".")), None)


def plugin_imports(root: Path, package: str, allowed: frozenset[str] = frozenset()) -> list[str]:
    """One line for each import of a plugin by another plugin, or by a module of the shared layer
    (but those in `allowed`), naming both."""
    plugins = plugin_packages(root, package)
    found = []
    for path in sorted(root.rglob("*.py")):
        module = module_name(path, root, package)
        importer = _owner(module, plugins)
        if importer is None and module in allowed:
            continue
        for line, names in imports(path, root, package):
            imported, other = next(((name, owner) for name in names
                                    if (owner := _owner(name, plugins)) not in (None, importer)), (None, None))
            if other is None:
                continue
            where = f"{path.relative_to(root.parent).as_posix()}:{line}"
            if importer:
                found.append(f"the plugin {importer} imports {imported} of the plugin {other} ({where}): "
                             "move what they share into the plugins' shared layer (plugins/*.py)")
            else:
                found.append(f"the shared layer's {module} imports {imported} of the plugin {other} ({where}): "
                             "the shared layer is what plugins build on, it builds on none of them")
    return found


def test_the_check_finds_a_plugin_importing_another_wherever_the_import_stands(tmp_path):
    root = tmp_path / "plugins"
    for name, source in {
            "__init__.py": "",
            "wire.py": "def frame(): ...\n",
            "bus.py": "def open_bus():\n    from .alpha.driver import open_bus\n",
            "alpha/__init__.py": "",
            "alpha/driver.py": "from ..wire import frame\n",
            "alpha/plugin.py": "def triadcal_register_devices(registry): ...\n",
            "beta/__init__.py": "",
            "beta/plugin.py": ("from . import driver\n"
                               "def triadcal_register_devices(registry):\n"
                               "    from triadcal.plugins.alpha import driver\n"),
            "beta/driver.py": "import triadcal.plugins.gamma.protocol as p\n",
            "gamma/__init__.py": "from .. import alpha\n",
            "gamma/protocol.py": "",
            "gamma/hooks/plugin.py": "def triadcal_register_devices(registry): ...\n"}.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(source)
    assert plugin_packages(root, PACKAGE) == {f"{PACKAGE}.{p}" for p in ("alpha", "beta", "gamma")}
    between_plugins = "move what they share into the plugins' shared layer (plugins/*.py)"
    found = plugin_imports(root, PACKAGE)
    assert found == [
        f"the plugin {PACKAGE}.beta imports {PACKAGE}.gamma.protocol of the plugin {PACKAGE}.gamma "
        f"(plugins/beta/driver.py:1): {between_plugins}",
        f"the plugin {PACKAGE}.beta imports {PACKAGE}.alpha of the plugin {PACKAGE}.alpha "
        f"(plugins/beta/plugin.py:3): {between_plugins}",
        f"the shared layer's {PACKAGE}.bus imports {PACKAGE}.alpha.driver of the plugin {PACKAGE}.alpha "
        "(plugins/bus.py:2): the shared layer is what plugins build on, it builds on none of them",
        f"the plugin {PACKAGE}.gamma imports {PACKAGE}.alpha of the plugin {PACKAGE}.alpha "
        f"(plugins/gamma/__init__.py:1): {between_plugins}"]
    assert plugin_imports(root, PACKAGE, allowed=frozenset({f"{PACKAGE}.bus"})) == found[:2] + found[3:]


def test_the_plugins_found_are_the_built_in_entry_points():
    entry_points = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"][PACKAGE]
    assert plugin_packages(PLUGINS, PACKAGE) == {module.rpartition(".")[0] for module in entry_points.values()}
    for name, module in entry_points.items():
        path = PLUGINS.joinpath(*module.removeprefix(PACKAGE + ".").split(".")).with_suffix(".py")
        assert registers_devices(path), f"the entry point {name} = {module}: no triadcal_register_devices in {path}"


def test_no_plugin_imports_another_and_the_shared_layer_imports_none():
    assert EMULATOR_SERVER in {module_name(p, PLUGINS, PACKAGE) for p in PLUGINS.rglob("*.py")}
    found = plugin_imports(PLUGINS, PACKAGE, allowed=frozenset({EMULATOR_SERVER}))
    assert not found, "\n".join(found)


# --- the engine and the view (issue 24): app/session is Qt-free, app/gui only draws ---------------

# What runs devices or filters: only the engine (app/session, in its own process) may import these.
ENGINE_ONLY = ("triadcal.estimator.static", "triadcal.estimator.scalar", "triadcal.estimator.dynamic.calibrator",
               "triadcal.estimator.dynamic.filter", "triadcal.estimator.multi.joint", "triadcal.app.session.devices",
               "triadcal.app.session.jobs", "triadcal.app.session.runner", "triadcal.app.recording.recorder")
DRIVER_PARTS = ("driver", "devices", "protocol", "emulator")  # a plugin's own modules that talk to hardware


def view_imports_of_the_engine(root: Path) -> list[str]:
    """Each import in app/gui of a calibrator, a device job or a plugin's driver, as 'file:line: module'."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for line, names in imports(path, root, "triadcal.app.gui"):
            for name in names:
                parts = name.split(".")
                is_driver = name.startswith("triadcal.plugins.") and len(parts) >= 4 and parts[3] in DRIVER_PARTS
                if is_driver or any(name == m or name.startswith(m + ".") for m in ENGINE_ONLY):
                    found.append(f"{path.relative_to(root)}:{line}: {name}")
                    break
    return found


def test_the_view_imports_no_calibrator_device_job_or_driver():
    assert view_imports_of_the_engine(Path(__file__).resolve().parents[1] / "app" / "gui") == []


def test_the_check_finds_the_view_reaching_into_the_engine(tmp_path):
    (tmp_path / "page.py").write_text("def f():\n    from triadcal.estimator.static import calibrate_static\n")
    (tmp_path / "panel.py").write_text("import triadcal.plugins.stand_serial.driver\n")
    (tmp_path / "plots.py").write_text("from triadcal.estimator.nominal import Nominal\n")
    assert view_imports_of_the_engine(tmp_path) == ["page.py:2: triadcal.estimator.static",
                                                    "panel.py:1: triadcal.plugins.stand_serial.driver"]


def test_the_engine_imports_no_qt():
    assert _forbidden_imports("triadcal.app.session", ["PySide6", "pyqtgraph", "shiboken6", "triadcal.app.gui"]) == ""
