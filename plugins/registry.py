"""The registry that plugins fill through the triadcal_register_devices hook."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, get_args

from .api import (
    Device,
    DeviceContext,
    DeviceKindName,
    LevelFactory,
    ModuleFactory,
    Settings,
    SettingsError,
    StandFactory,
)
from .settings import SettingsSchema

DEVICE_KINDS: tuple[DeviceKindName, ...] = get_args(DeviceKindName)  # in the order the app lists them


@dataclass(frozen=True)
class DeviceKind:
    """One device a plugin offers: how to build it and which settings it takes.

    `factory(settings, context)` returns a Stand, an AccelerometerModule or a LevelInput;
    `schema` types its settings, whose defaults the app's forms and profiles override.
    """

    kind: DeviceKindName
    name: str
    factory: StandFactory | ModuleFactory | LevelFactory
    description: str = ""
    schema: SettingsSchema = field(default_factory=lambda: SettingsSchema(()))
    plugin: str = ""

    @property
    def settings(self) -> Settings:
        """The defaults, by name."""
        return self.schema.defaults()

    def resolve(self, overrides: dict[str, Any]) -> Settings:
        """The settings the device gets: defaults and checked overrides; a SettingsError names
        the device, the setting and what it takes."""
        try:
            return self.schema.resolve(overrides)
        except SettingsError as exc:
            raise SettingsError(f"{self.kind} '{self.name}': {exc}") from None

    def create(self, context: DeviceContext, **overrides: Any) -> Device:
        settings = self.resolve(overrides)
        try:
            return self.factory(settings, context)
        except SettingsError as exc:  # settings that do not fit together, found by the factory
            raise SettingsError(f"{self.kind} '{self.name}': {exc}") from None


class DeviceRegistry:
    """What `triadcal_register_devices(registry)` receives: a plugin adds each device it offers."""

    def __init__(self, current_plugin: str = "") -> None:
        self._kinds: dict[tuple[DeviceKindName, str], DeviceKind] = {}
        self.current_plugin = current_plugin  # whose devices the add_* calls register

    def _check_free(self, kind: DeviceKindName, name: str, plugin: str) -> None:
        taken = self._kinds.get((kind, name))
        if taken is not None:
            raise ValueError(f"{kind} '{name}' is registered twice (by {taken.plugin} and {plugin})")

    def _add(self, kind: DeviceKindName, name: str, factory: StandFactory | ModuleFactory | LevelFactory,
             description: str, settings: SettingsSchema | Settings | None) -> None:
        key = (kind, name)
        self._check_free(kind, name, self.current_plugin)
        schema = settings if isinstance(settings, SettingsSchema) else SettingsSchema.from_defaults(settings or {})
        self._kinds[key] = DeviceKind(kind, name, factory, description, schema, self.current_plugin)

    def add_stand(self, name: str, factory: StandFactory, *, description: str = "",
                  settings: SettingsSchema | Settings | None = None) -> None:
        self._add("stand", name, factory, description, settings)

    def add_module(self, name: str, factory: ModuleFactory, *, description: str = "",
                   settings: SettingsSchema | Settings | None = None) -> None:
        self._add("module", name, factory, description, settings)

    def add_level(self, name: str, factory: LevelFactory, *, description: str = "",
                  settings: SettingsSchema | Settings | None = None) -> None:
        self._add("level", name, factory, description, settings)

    def get(self, kind: DeviceKindName, name: str) -> DeviceKind:
        try:
            return self._kinds[(kind, name)]
        except KeyError:
            names = ", ".join(self.names(kind)) or "none"
            raise KeyError(f"no {kind} named '{name}'; available: {names}") from None

    def names(self, kind: DeviceKindName) -> list[str]:
        return sorted(n for k, n in self._kinds if k == kind)

    def all(self) -> list[DeviceKind]:
        return list(self._kinds.values())

    def of_plugin(self, plugin: str) -> list[DeviceKind]:
        return [k for k in self._kinds.values() if k.plugin == plugin]

    def adopt(self, other: DeviceRegistry) -> None:
        """Take all of `other`'s devices (one plugin's hook filled it), or none when a name is taken."""
        for kind, name in other._kinds:
            self._check_free(kind, name, other._kinds[(kind, name)].plugin)
        self._kinds.update(other._kinds)
