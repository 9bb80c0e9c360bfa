"""Build the plugin manager: find, load, validate and call every triadcal plugin.

The application calls `load_plugins()` once at start (never at import time); tests
call it with `discover=False` and their own plugin objects in `extra`.

    plugins = load_plugins()                     # entry points of group triadcal.plugins
    plugins.registry.get("stand", "sim").create(context, preset="static-12")
    for s in plugins.statuses: print(s.name, s.kinds, s.version, s.status)

Each entry point is loaded on its own (pluggy's load_setuptools_entrypoints stops at
the first broken one), so one broken plugin is listed with its error and the others
still load; one that calls sys.exit() or raises KeyboardInterrupt at import is marked failed
too, and so is one whose import or hook does not finish within LOAD_TIMEOUT_S. The built-in
plugins load first, so a third-party plugin registering a device name they already use
is the one marked failed. `TRIADCAL_DISABLE_PLUGINS=name1,name2` disables plugins by name: they are
not even imported.
"""
from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from importlib import metadata
from typing import Any

import pluggy

from . import hookspecs
from .api import DeviceKindName
from .registry import DEVICE_KINDS, DeviceRegistry

DISABLE_ENV = "TRIADCAL_DISABLE_PLUGINS"
BUILTIN_PACKAGE = f"{__package__}."  # triadcal.plugins.
# Per plugin, for its import and again for its hook: 100 times the slowest built-in import
# (0.1 s, warm), room for a heavy dependency on a cold disk, and short enough that a plugin
# that hangs costs the start a few seconds, not forever.
LOAD_TIMEOUT_S = 10.0


class PluginState(StrEnum):
    LOADED = "loaded"
    FAILED = "failed"
    DISABLED = "disabled"


@dataclass(frozen=True)
class PluginStatus:
    """One plugin as `triadcal plugins` shows it: its state and, when it failed, why."""

    name: str
    kinds: tuple[DeviceKindName, ...] = ()  # device kinds it registered, in the order of DEVICE_KINDS
    version: str = ""
    state: PluginState = PluginState.LOADED
    error: str | None = None  # the reason, when FAILED
    devices: tuple[str, ...] = ()  # "stand:sim", "module:sim", ...

    @property
    def loaded(self) -> bool:
        return self.state is PluginState.LOADED

    @property
    def status(self) -> str:
        """The state as a person reads it: 'loaded', 'disabled' or 'failed: reason'."""
        return f"{self.state}: {self.error}" if self.state is PluginState.FAILED else str(self.state)


@dataclass
class PluginSet:
    registry: DeviceRegistry
    statuses: list[PluginStatus]
    manager: pluggy.PluginManager = field(repr=False)

    def status(self, name: str) -> PluginStatus:
        for s in self.statuses:
            if s.name == name:
                return s
        raise KeyError(f"no plugin named '{name}'; known: {', '.join(s.name for s in self.statuses) or 'none'}")

    def versions(self) -> dict[str, str]:
        """Loaded plugins and their versions: what a recording stores."""
        return {s.name: s.version for s in self.statuses if s.loaded}


def disabled_from_environment(environ: Mapping[str, str] | None = None) -> set[str]:
    value = (os.environ if environ is None else environ).get(DISABLE_ENV, "")
    return {name.strip() for name in value.split(",") if name.strip()}


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _new_manager() -> pluggy.PluginManager:
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    return pm


def _entry_points() -> list[metadata.EntryPoint]:
    seen, unique = set(), []
    for ep in metadata.entry_points(group=hookspecs.ENTRY_POINT_GROUP):
        if (ep.name, ep.value) not in seen:  # the same distribution found twice on sys.path
            seen.add((ep.name, ep.value))
            unique.append(ep)
    # The built-in plugins first, so that they win a device-name clash and the intruder is the one that fails.
    return sorted(unique, key=lambda ep: (not _is_builtin(ep), ep.name))


def _is_builtin(ep: metadata.EntryPoint) -> bool:
    return ep.value.startswith(BUILTIN_PACKAGE)


def _candidates(discover: bool, extra) -> list[tuple[str, str, object]]:
    """(name, version, loader) for each plugin; loader() returns the plugin object."""
    found = []
    if discover:
        for ep in _entry_points():
            version = ep.dist.version if ep.dist is not None else ""
            found.append((ep.name, version, ep.load))
    items = extra.items() if isinstance(extra, Mapping) else extra
    for item in items:
        name, obj = item if isinstance(item, tuple) else (getattr(item, "__name__", type(item).__name__), item)
        found.append((name, str(getattr(obj, "__version__", "")), lambda obj=obj: obj))
    return found


class PluginLoadError(Exception):
    """A plugin's own code failed or hung while it was loaded; the message is the reason shown."""


def _bounded(call: Callable[[], Any], timeout_s: float, what: str) -> Any:
    """call()'s result, run in a worker thread that is waited for at most timeout_s.

    A thread, not a child process: probing each import in a subprocess would cost a Python start per
    plugin at every launch and still leave the import to be done again here. Whatever the call raises,
    KeyboardInterrupt and SystemExit too, was raised in the worker, so it is the plugin's own and comes
    back as a PluginLoadError; a real Ctrl-C reaches the main thread, waiting in join(), and stops the
    program as always. A call that hangs is left in its daemon thread (Python cannot stop one).
    """
    outcome: list[tuple[bool, Any]] = []

    def work() -> None:
        try:
            outcome.append((True, call()))
        except BaseException as exc:  # the plugin's, whatever it is: reported, never propagated
            outcome.append((False, exc))

    worker = threading.Thread(target=work, name=f"plugin {what}", daemon=True)
    worker.start()
    worker.join(timeout_s)
    if not outcome:
        raise PluginLoadError(f"{what} did not finish within {timeout_s:g} s (left running, ignored)")
    done, value = outcome[0]
    if not done:
        raise PluginLoadError(_reason(value))
    return value


def _register(pm: pluggy.PluginManager, name: str, plugin: object) -> None:
    """Register one plugin, and check its hook names against the specs."""
    pm.register(plugin, name=name)
    try:
        pm.check_pending()  # a misspelled @hookimpl: the earlier plugins passed, so it is this one
    except pluggy.PluginValidationError:
        pm.unregister(name=name)
        raise


def load_plugins(*, discover: bool = True, extra: Iterable[object] | Mapping[str, object] = (),
                 disabled: Iterable[str] | None = None, timeout_s: float | None = None) -> PluginSet:
    """Load the plugins and let each register its devices.

    discover: read the entry points of group `triadcal.plugins` (the built-in plugins too).
    extra: more plugin objects (modules or instances), as objects, (name, object) pairs or
        a name -> object mapping.
    disabled: names not to load; None reads TRIADCAL_DISABLE_PLUGINS.
    timeout_s: the bound on each plugin's import and on its hook; None: LOAD_TIMEOUT_S.
    """
    timeout_s = LOAD_TIMEOUT_S if timeout_s is None else timeout_s
    disabled = disabled_from_environment() if disabled is None else set(disabled)
    pm = _new_manager()
    registry = DeviceRegistry()
    statuses = []
    for name, version, loader in _candidates(discover, extra):
        if name in disabled:
            statuses.append(PluginStatus(name, version=version, state=PluginState.DISABLED))
            continue
        if pm.has_plugin(name):
            statuses.append(PluginStatus(name, version=version, state=PluginState.FAILED,
                                         error=f"a plugin named '{name}' is already loaded"))
            continue
        try:
            _register(pm, name, _bounded(loader, timeout_s, "its import"))
            _call_register_devices(pm, name, registry, timeout_s)
        except Exception as exc:  # any plugin defect is shown, never swallowed; its own code ran in _bounded
            if pm.has_plugin(name):
                pm.unregister(name=name)
            reason = str(exc) if isinstance(exc, PluginLoadError) else _reason(exc)
            statuses.append(PluginStatus(name, version=version, state=PluginState.FAILED, error=reason))
            continue
        devices = registry.of_plugin(name)
        kinds = tuple(k for k in DEVICE_KINDS if any(d.kind == k for d in devices))
        statuses.append(PluginStatus(name, kinds, version,
                                     devices=tuple(f"{d.kind}:{d.name}" for d in devices)))
    return PluginSet(registry, statuses, pm)


def _call_register_devices(pm: pluggy.PluginManager, name: str, registry: DeviceRegistry, timeout_s: float) -> None:
    """Call the hook for this plugin alone, so that what it adds is attributed to it, into a registry
    of its own: a hook that fails or hangs (and may go on adding later) leaves nothing in `registry`."""
    others = [p for p in pm.get_plugins() if pm.get_name(p) != name]
    caller = pm.subset_hook_caller("triadcal_register_devices", remove_plugins=others)
    own = DeviceRegistry(name)
    _bounded(lambda: caller(registry=own), timeout_s, "its triadcal_register_devices hook")
    registry.adopt(own)
