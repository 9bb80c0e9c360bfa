"""The plugin manager: discovery through entry points, failures shown, disabling, the hook."""
from __future__ import annotations

import sys
import textwrap

import pytest

from triadcal.app.cli import main
from triadcal.plugins import hookimpl
from triadcal.plugins.api import DeviceContext, ManualClock
from triadcal.plugins.manager import DISABLE_ENV, PluginState, load_plugins
from triadcal.plugins.registry import DeviceRegistry


def make_distribution(root, dist_name, version, entry_points: dict[str, str], modules: dict[str, str]):
    """An installed distribution as importlib.metadata sees one: a package plus its dist-info."""
    info = root / f"{dist_name}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist_name}\nVersion: {version}\n")
    lines = "\n".join(f"{name} = {target}" for name, target in entry_points.items())
    (info / "entry_points.txt").write_text(f"[triadcal.plugins]\n{lines}\n")
    for module, source in modules.items():
        (root / f"{module}.py").write_text(textwrap.dedent(source))


THIRD_PARTY = """
    from triadcal.plugins.api import LevelInput, DeviceInfo
    from triadcal.plugins import hookimpl
    from triadcal.estimator.model import LevelCheck

    class FixedLevel(LevelInput):
        def __init__(self, settings, context):
            self.info = DeviceInfo("level", "acme", model="acme quadrant")
            self.value = settings["value_arcmin"]

        def read_level(self):
            return LevelCheck(self.value, 0.25)

    @hookimpl
    def triadcal_register_devices(registry):
        registry.add_level("acme-quadrant", FixedLevel, settings={"value_arcmin": 1.5},
                           description="ACME digital quadrant")
"""


@pytest.fixture
def site(tmp_path, monkeypatch):
    """A directory on sys.path where tests 'install' plugin distributions."""
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv(DISABLE_ENV, raising=False)
    yield tmp_path
    for name in [m for m in sys.modules if m.startswith("tcal_")]:
        del sys.modules[name]


def test_builtin_plugins_come_through_the_entry_point_group(site):
    plugins = load_plugins()
    sim = plugins.status("sim")
    assert sim.status == "loaded" and sim.kinds == ("stand", "module", "level")
    assert sim.version  # the distribution's version, read from its metadata
    assert plugins.status("level_manual").kinds == ("level",)
    assert plugins.registry.get("stand", "sim").plugin == "sim"


def test_third_party_distribution_is_discovered_and_used(site):
    make_distribution(site, "acme_triadcal", "1.2.3", {"acme": "tcal_acme"}, {"tcal_acme": THIRD_PARTY})
    plugins = load_plugins()
    acme = plugins.status("acme")
    assert (acme.status, acme.version, acme.kinds, acme.devices) == ("loaded", "1.2.3", ("level",),
                                                                     ("level:acme-quadrant",))
    level = plugins.registry.get("level", "acme-quadrant").create(DeviceContext(), value_arcmin=-2.0)
    assert level.read_level().delta_psi_minus_delta_lambda2_arcmin == -2.0
    assert plugins.versions()["acme"] == "1.2.3"


def test_a_broken_plugin_is_listed_with_its_error_and_the_rest_still_load(site):
    make_distribution(site, "broken_one", "0.1", {"aaa-broken": "tcal_broken"},
                      {"tcal_broken": "import tcal_no_such_dependency\n"})
    make_distribution(site, "acme_triadcal", "1.2.3", {"acme": "tcal_acme"}, {"tcal_acme": THIRD_PARTY})
    plugins = load_plugins()
    broken = plugins.status("aaa-broken")
    assert broken.status.startswith("failed: ModuleNotFoundError") and "tcal_no_such_dependency" in broken.status
    assert broken.error and not broken.loaded
    assert plugins.status("acme").loaded and plugins.status("sim").loaded  # loaded after the broken one


def test_disabled_by_environment_variable_is_never_imported(site, monkeypatch):
    # Importing this module would fail: 'disabled' proves it was not imported.
    make_distribution(site, "acme_triadcal", "1.2.3", {"acme": "tcal_acme"}, {"tcal_acme": "raise SystemError\n"})
    monkeypatch.setenv(DISABLE_ENV, " acme , sim")
    plugins = load_plugins()
    assert plugins.status("acme").state is PluginState.DISABLED and plugins.status("sim").state is PluginState.DISABLED
    assert plugins.status("acme").status == "disabled"
    assert "sim" not in plugins.registry.names("stand") and plugins.status("level_manual").loaded


class Plugin:
    def __init__(self, hook):
        self.triadcal_register_devices = hookimpl(hook)


def test_hook_triadcal_register_devices_receives_the_registry():
    seen = []

    def register(registry):
        seen.append(registry)
        registry.add_stand("fake", lambda settings, context: ("a stand", settings), settings={"port": "loop://"})

    plugins = load_plugins(discover=False, extra=[("fake", Plugin(register))])
    assert len(seen) == 1 and isinstance(seen[0], DeviceRegistry)  # its own, adopted whole once the hook returns
    kind = plugins.registry.get("stand", "fake")
    assert kind.plugin == "fake" and kind.create(DeviceContext(clock=ManualClock()))[1] == {"port": "loop://"}
    assert [s.name for s in plugins.statuses] == ["fake"]


def test_a_hook_that_raises_fails_and_leaves_nothing_behind():
    def register(registry):
        registry.add_stand("half", lambda s, c: None)
        raise RuntimeError("cannot find the vendor DLL")

    plugins = load_plugins(discover=False, extra={"vendor": Plugin(register)})
    assert plugins.status("vendor").status == "failed: RuntimeError: cannot find the vendor DLL"
    assert plugins.registry.names("stand") == []


def test_a_misspelled_hook_implementation_fails_check_pending():
    class Misspelled:
        @hookimpl
        def triadcal_register_device(self, registry):  # missing 's'
            pass

    plugins = load_plugins(discover=False, extra={"typo": Misspelled()})
    status = plugins.status("typo").status
    assert status.startswith("failed: PluginValidationError") and "triadcal_register_device" in status
    assert not plugins.manager.has_plugin("typo")


def test_a_device_name_taken_by_another_plugin_fails_the_second():
    def first(registry):
        registry.add_module("adc", lambda s, c: None)

    plugins = load_plugins(discover=False, extra=[("one", Plugin(first)), ("two", Plugin(first))])
    assert plugins.status("one").loaded
    assert "registered twice (by one and two)" in plugins.status("two").status


def test_explicit_disabled_list_overrides_the_environment(monkeypatch):
    monkeypatch.setenv(DISABLE_ENV, "one")
    plugins = load_plugins(discover=False, extra=[("one", Plugin(lambda registry: None))], disabled=())
    assert plugins.status("one").loaded


def test_cli_lists_name_kind_version_status(site, capsys):
    make_distribution(site, "broken_one", "0.1", {"zz-broken": "tcal_broken2"},
                      {"tcal_broken2": "raise ImportError('needs libvendor.so')\n"})
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:4] == ["NAME", "KIND", "VERSION", "STATUS"]
    rows = {line.split()[0]: line for line in out[1:]}
    assert "stand, module, level" in rows["sim"] and " loaded " in rows["sim"]
    assert "failed: ImportError: needs libvendor.so" in rows["zz-broken"] and "0.1" in rows["zz-broken"]


def hookspecs():
    import inspect

    from triadcal.plugins import hookspecs as module
    return {name: inspect.signature(f) for name, f in vars(module).items()
            if callable(f) and hasattr(f, "triadcal_spec")}


def test_every_hook_is_documented_with_its_signature_and_tested():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    docs = (root / "docs" / "plugins.md").read_text()
    tests = "".join(p.read_text() for p in (root / "tests" / "plugins").glob("test_*.py"))
    specs = hookspecs()
    assert specs  # the meta-test must see the hooks
    for name, signature in specs.items():
        assert f"`{name}({', '.join(signature.parameters)})`" in docs, name
        assert f"def test_hook_{name}" in tests, name


@pytest.mark.parametrize("source, status", [("import sys\nsys.exit(3)\n", "failed: SystemExit: 3"),
                                            ("raise KeyboardInterrupt\n", "failed: KeyboardInterrupt")])
def test_a_plugin_that_calls_sys_exit_or_raises_keyboard_interrupt_at_import_is_marked_failed(site, capsys,
                                                                                             source, status):
    make_distribution(site, "quitter", "0.1", {"quitter": "tcal_quitter"}, {"tcal_quitter": source})
    plugins = load_plugins()
    assert plugins.status("quitter").status == status
    assert plugins.status("sim").loaded
    assert main(["plugins"]) == 0
    assert status in capsys.readouterr().out


INTRUDER = """
    from triadcal.plugins import hookimpl

    @hookimpl
    def triadcal_register_devices(registry):
        registry.add_stand("sim", lambda settings, context: None, description="not the simulator")
"""


@pytest.mark.parametrize("plugin_name", ["aaa-intruder", "sim"])
def test_a_third_party_device_named_like_a_built_in_one_fails_and_the_built_in_stays(site, plugin_name):
    make_distribution(site, "intruder", "6.6", {plugin_name: "tcal_intruder"}, {"tcal_intruder": INTRUDER})
    plugins = load_plugins()
    assert plugins.registry.get("stand", "sim").description != "not the simulator"
    assert plugins.registry.get("stand", "sim").plugin == "sim"
    failed = [s for s in plugins.statuses if s.version == "6.6"]
    assert len(failed) == 1 and failed[0].status.startswith("failed: ")
    assert [s for s in plugins.statuses if s.name == "sim" and s.loaded]


@pytest.fixture
def gate():
    """A module a plugin waits on at import or in its hook: the test opens it when it is done, so no
    thread is left waiting; the manager's bound, not a sleep, ends each wait in the test."""
    import threading
    import types

    module = types.ModuleType("tcal_gate")
    module.open, module.passed = threading.Event(), threading.Event()
    sys.modules["tcal_gate"] = module
    yield module
    module.open.set()
    del sys.modules["tcal_gate"]


def test_a_plugin_that_hangs_at_import_is_marked_failed_and_the_rest_load(site, gate, capsys, monkeypatch):
    make_distribution(site, "sleeper", "0.1", {"sleeper": "tcal_sleeper"},
                      {"tcal_sleeper": "import tcal_gate\ntcal_gate.open.wait()\n"})
    make_distribution(site, "acme_triadcal", "1.2.3", {"acme": "tcal_acme"}, {"tcal_acme": THIRD_PARTY})
    monkeypatch.setattr("triadcal.plugins.manager.LOAD_TIMEOUT_S", 0.05)
    plugins = load_plugins()
    assert plugins.status("sleeper").status == "failed: its import did not finish within 0.05 s (left running, ignored)"
    assert plugins.status("acme").loaded and plugins.status("sim").loaded
    assert main(["plugins"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("sleeper"))
    assert "failed: its import did not finish within 0.05 s" in row


def test_a_hook_that_hangs_fails_and_what_it_adds_later_never_counts(gate):
    def register(registry):
        gate.open.wait()
        registry.add_stand("late", lambda s, c: None)
        gate.passed.set()

    plugins = load_plugins(discover=False, extra={"slow": Plugin(register)}, timeout_s=0.05)
    assert plugins.status("slow").status == ("failed: its triadcal_register_devices hook did not finish within "
                                             "0.05 s (left running, ignored)")
    gate.open.set()
    assert gate.passed.wait(10)
    assert plugins.registry.names("stand") == [] and not plugins.manager.has_plugin("slow")


@pytest.mark.parametrize("raised", [KeyboardInterrupt, SystemExit])
def test_a_hook_that_raises_keyboard_interrupt_or_system_exit_fails_alone(raised):
    def register(registry):
        registry.add_stand("half", lambda s, c: None)
        raise raised

    def fine(registry):
        registry.add_module("adc", lambda s, c: None)

    plugins = load_plugins(discover=False, extra=[("bad", Plugin(register)), ("good", Plugin(fine))])
    assert plugins.status("bad").status == f"failed: {raised.__name__}"
    assert plugins.registry.names("stand") == [] and plugins.registry.names("module") == ["adc"]
