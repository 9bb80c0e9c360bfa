"""What the window recalls of the last session: the wizard's session fields and, per profile,
the device the engineer last connected for each role with its settings (a plain dict).

Values are stored as JSON in app.gui.window_settings; a value that no longer fits (a
plugin since removed, a setting it no longer has, a hand-edited file) is skipped, so the
profile's or the session's default stands.
"""
from __future__ import annotations

import json

from triadcal.app.session.profile import DeviceChoice
from triadcal.app.session.settings import SessionSettings
from triadcal.plugins.registry import DEVICE_KINDS, DeviceRegistry

from .window_settings import WindowSettings


def _text(value) -> str:
    if not isinstance(value, str):
        raise ValueError(value)
    return value


def _number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(value)
    return float(value)


def _triple(value) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(value)
    x, y, z = (_number(v) for v in value)
    return x, y, z


def _optional_triple(value) -> tuple[float, float, float] | None:
    return None if value is None else _triple(value)


def _flag(value) -> bool:
    if not isinstance(value, bool):
        raise ValueError(value)
    return value


# The fields of SessionSettings the session page sets, and the run order; each with its check.
SESSION_FIELDS = {"operator": _text, "serial": _text, "K_nominal": _triple, "W0_nominal": _triple,
                  "R_nominal_mm": _triple, "accuracy_class_mg": _number, "range_g": _number, "coverage_k": _number,
                  "known_dR_mm": _optional_triple, "static_first": _flag}


def remember_session(settings: SessionSettings, memory: WindowSettings) -> None:
    for name in SESSION_FIELDS:
        memory.set_value(name, json.dumps(getattr(settings, name)))


def recall_session(settings: SessionSettings, memory: WindowSettings) -> None:
    for name, check in SESSION_FIELDS.items():
        text = memory.value(name)
        if not text:
            continue
        try:
            setattr(settings, name, check(json.loads(text)))
        except ValueError:  # not JSON, or not this field's type: the default stands
            continue


def remember_devices(choices: dict[str, DeviceChoice], profile: str, memory: WindowSettings) -> None:
    for kind, choice in choices.items():
        plain = {key: value for key, value in choice.settings.items() if _is_json(value)}
        memory.set_value(f"{profile}/{kind}", json.dumps({"device": choice.device, "settings": plain}), group="devices")


def recall_devices(profile: str, memory: WindowSettings, registry: DeviceRegistry) -> dict[str, DeviceChoice]:
    """The last connected choice per role that the installed plugins still offer."""
    out = {}
    for kind in DEVICE_KINDS:
        stored = _load(memory.value(f"{profile}/{kind}", group="devices"))
        if not isinstance(stored, dict) or stored.get("device") not in registry.names(kind):
            continue
        known = registry.get(kind, stored["device"]).settings
        settings = stored.get("settings") if isinstance(stored.get("settings"), dict) else {}
        out[kind] = DeviceChoice(stored["device"], {k: v for k, v in settings.items() if k in known})
    return out


def _load(text: str):
    try:
        return json.loads(text) if text else None
    except ValueError:
        return None


def _is_json(value) -> bool:
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True
