"""Typed device settings: each setting a device takes, with its type, unit, range or choices,
default and a one-line doc (Qt-free, part of the plugin API).

A plugin registers a `SettingsSchema`; the registry checks every override against it, the
command line's `--*-set KEY=VALUE` parses text through it and the GUI's Devices panel draws
its form from it, so all three accept and refuse the same values with the same one line.
A plain dict of defaults (what plugins registered before) is read as a schema whose types
are those of its defaults (`SettingsSchema.from_defaults`).
"""
from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

from .api import Settings, SettingsError

# What a value is, and so which editor the form draws: a number (a spin box with the unit),
# a flag (a check box), text (a line, or a drop-down when there are choices), a serial port
# (the ports serial.tools.list_ports finds), a python-can interface or channel (the ones
# python-can knows or detects), a file path, a fixed-length list of numbers, or any object
# (a value the app sets, such as the virtual lab's SimulationConfig; no editor).
SettingType = Literal["int", "float", "bool", "text", "serial-port", "can-interface", "can-channel", "file",
                      "floats", "object"]
SETTING_TYPES: tuple[SettingType, ...] = get_args(SettingType)
TEXT_TYPES = ("text", "serial-port", "can-interface", "can-channel", "file")
NONE_WORDS = ("", "none", "null")  # what `--*-set key=` takes for "not set" where None is allowed


def _inferred_type(default: Any) -> SettingType:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "text"
    if isinstance(default, (list, tuple)) and all(isinstance(v, (int, float)) for v in default):
        return "floats"
    return "object"


def _words(name: str, unit: str) -> str:
    """sample_rate_hz with unit Hz: 'Sample rate'; peak_acc_deg_s2 with deg/s2: 'Peak acc'."""
    suffix = "_" + re.sub(r"[^a-z0-9]+", "_", unit.lower()).strip("_")
    if unit and name.endswith(suffix) and len(name) > len(suffix):
        name = name[: -len(suffix)]
    words = name.replace("_", " ").strip()
    return words[:1].upper() + words[1:]


@dataclass(frozen=True)
class Setting:
    """One setting. `type` None takes the default's; `optional` allows None (the doc says what
    None means, e.g. "the preset's"); `minimum`/`maximum` bound a number (each of `floats`);
    `choices` make it a drop-down; `length` is the number of values of `floats`; `label` is
    the short name a form shows (without the unit), where the one read from the name is poor."""

    name: str
    default: Any
    doc: str
    type: SettingType | None = None
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] = ()
    optional: bool = False
    length: int | None = None
    label: str = ""

    def __post_init__(self) -> None:
        if self.type is None:
            object.__setattr__(self, "type", _inferred_type(self.default))
        if self.type not in SETTING_TYPES:
            raise ValueError(f"setting '{self.name}': type {self.type!r} is not one of {', '.join(SETTING_TYPES)}")
        object.__setattr__(self, "choices", tuple(self.choices))
        self.check(self.default)  # a default outside its own range is the plugin's bug: found at registration

    @property
    def kind(self) -> SettingType:
        assert self.type is not None  # set by __post_init__
        return self.type

    def title(self) -> str:
        """The name a person reads: the label, else the name without its unit's suffix, in
        words, then the unit: 'Sample rate, Hz' for sample_rate_hz."""
        words = self.label or _words(self.name, self.unit)
        return f"{words}, {self.unit}" if self.unit else words

    def allowed(self) -> str:
        """What the setting takes, in words: '1..1000 Hz', 'one of csv, regex, binary'."""
        if self.choices:
            text = "one of " + ", ".join(str(c) for c in self.choices)
        elif self.kind in ("int", "float", "floats"):
            low = "" if self.minimum is None else f"{self.minimum:g}"
            high = "" if self.maximum is None else f"{self.maximum:g}"
            what = {"int": "an integer", "float": "a number",
                    "floats": f"{self.length or 'a list of'} numbers"}[self.kind]
            text = f"{what} {low}..{high}".rstrip(". ") if low or high else what
            text += f" {self.unit}" if self.unit else ""
        else:
            text = {"bool": "true or false", "object": "a value the app sets"}.get(self.kind, "text")
        return text + (", or none" if self.optional else "")

    def _refuse(self, value: Any, problem: str = "") -> SettingsError:
        return SettingsError(f"setting '{self.name}' = {value!r}: {problem or 'not allowed'}; "
                             f"it takes {self.allowed()}")

    def check(self, value: Any) -> Any:
        """The value as the device gets it (an int for a float setting becomes a float);
        a SettingsError naming the setting and what it takes if it is not allowed."""
        if value is None:
            if self.optional or self.kind == "object":
                return None
            raise self._refuse(value, "must be set")
        if self.kind == "object":
            return value
        if self.kind == "floats":
            if not isinstance(value, (list, tuple)) or (self.length is not None and len(value) != self.length):
                raise self._refuse(value)
            return [self._number(v, value, integer=False) for v in value]
        if self.kind in ("int", "float"):
            checked: Any = self._number(value, value, integer=self.kind == "int")
        elif self.kind == "bool":
            if not isinstance(value, bool):
                raise self._refuse(value)
            checked = value
        elif self.kind == "can-channel" and isinstance(value, int) and not isinstance(value, bool):
            checked = value  # Kvaser and others number their channels
        else:
            if not isinstance(value, str):
                raise self._refuse(value)
            checked = value
        if self.choices and checked not in self.choices:
            raise self._refuse(value)
        return checked

    def _number(self, value: Any, whole: Any, *, integer: bool) -> float | int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self._refuse(whole)
        if integer:
            if value != int(value):
                raise self._refuse(whole, "not an integer")
            number: float | int = int(value)
        else:
            number = float(value)
        if self.minimum is not None and number < self.minimum:
            raise self._refuse(whole, f"below {self.minimum:g}")
        if self.maximum is not None and number > self.maximum:
            raise self._refuse(whole, f"above {self.maximum:g}")
        return number

    def parse(self, text: str) -> Any:
        """The value typed as text (a command line's KEY=VALUE, a form's line), checked."""
        stripped = text.strip()
        if (self.optional or self.kind == "object") and stripped.lower() in NONE_WORDS:
            return None
        value: Any = stripped
        try:
            if self.kind == "int":
                value = int(stripped, 0)  # 0x21 for a CAN node id
            elif self.kind == "float":
                value = float(stripped)
            elif self.kind == "bool":
                words = {"true": True, "yes": True, "on": True, "1": True,
                         "false": False, "no": False, "off": False, "0": False}
                value = words.get(stripped.lower(), stripped)
            elif self.kind == "floats":
                value = (json.loads(stripped) if stripped.startswith("[")
                         else [float(v) for v in stripped.split(",")])
            elif self.kind == "object":
                value = json.loads(stripped)
            else:
                value = text  # text keeps its spaces: a delimiter may be one
        except ValueError:  # json.JSONDecodeError is one
            raise self._refuse(stripped) from None
        return self.check(value)


@dataclass(frozen=True)
class SettingsSchema:
    """The settings of one device, in the order a form shows them."""

    settings: tuple[Setting, ...]
    _by_name: dict[str, Setting] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_name = {s.name: s for s in self.settings}
        if len(by_name) != len(self.settings):
            names = [s.name for s in self.settings]
            raise ValueError(f"settings named twice: {', '.join(sorted({n for n in names if names.count(n) > 1}))}")
        object.__setattr__(self, "_by_name", by_name)

    @classmethod
    def of(cls, *settings: Setting) -> SettingsSchema:
        return cls(tuple(settings))

    @classmethod
    def from_defaults(cls, defaults: Mapping[str, Any]) -> SettingsSchema:
        """A plain dict of defaults as a schema: each setting's type is its default's, with no
        unit, range or doc (how a plugin that predates typed settings still registers)."""
        return cls(tuple(Setting(name, value, "", optional=value is None) for name, value in defaults.items()))

    def with_settings(self, *more: Setting) -> SettingsSchema:
        """This schema and more settings (a setting of the same name replaces the one here)."""
        replaced = {s.name for s in more}
        return SettingsSchema(tuple(s for s in self.settings if s.name not in replaced) + more)

    def __iter__(self) -> Iterator[Setting]:
        return iter(self.settings)

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __getitem__(self, name: str) -> Setting:
        return self._by_name[name]

    def names(self) -> list[str]:
        return [s.name for s in self.settings]

    def defaults(self) -> Settings:
        return {s.name: s.default for s in self.settings}

    def _unknown(self, names: set[str]) -> SettingsError:
        return SettingsError(f"no setting(s) {', '.join(sorted(names))}; "
                             f"it takes {', '.join(sorted(self._by_name)) or 'none'}")

    def resolve(self, overrides: Mapping[str, Any]) -> Settings:
        """The defaults with the overrides, each checked; a SettingsError for an unknown name
        or a value its setting does not take."""
        unknown = set(overrides) - set(self._by_name)
        if unknown:
            raise self._unknown(unknown)
        return {**self.defaults(), **{name: self[name].check(value) for name, value in overrides.items()}}

    def parse(self, texts: Mapping[str, str]) -> Settings:
        """Text values by name (the command line's KEY=VALUE pairs), parsed and checked."""
        unknown = set(texts) - set(self._by_name)
        if unknown:
            raise self._unknown(unknown)
        return {name: self[name].parse(text) for name, text in texts.items()}
