"""Profiles: which device plugins the app opens and with which settings (Qt-free).

A profile is a JSON file; `sim` (resources/profiles/sim.json) is the default and uses
the simulated devices. A name is looked up in resources/profiles, anything else is a path.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from triadcal.estimator.errors import InputError
from triadcal.estimator.jsonfile import read_json
from triadcal.plugins.registry import DEVICE_KINDS
from triadcal.resources import resource_dir

PROFILE_DIR = resource_dir("profiles")


class ProfileError(InputError):
    """A profile that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class DeviceChoice:
    device: str
    settings: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Profile:
    name: str
    devices: dict[str, DeviceChoice]  # kind -> choice
    instant: bool = False
    session: dict = field(default_factory=dict)  # defaults of the wizard's session page
    description: str = ""


def profile_path(name_or_path: str) -> Path:
    path = Path(name_or_path)
    if path.suffix == ".json" or path.exists():
        return path
    return PROFILE_DIR / f"{name_or_path}.json"


def load_profile(name_or_path: str) -> Profile:
    path = profile_path(name_or_path)
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in PROFILE_DIR.glob("*.json"))) or "none"
        raise ProfileError(f"{path}: no such profile (built-in profiles: {known})")
    doc = read_json(path, ProfileError)
    if not isinstance(doc, dict):
        raise ProfileError(f"{path.name}: a profile must be a JSON object")
    devices = {}
    for kind in DEVICE_KINDS:
        entry = doc.get(kind)
        if not isinstance(entry, dict) or not isinstance(entry.get("device"), str):
            raise ProfileError(f"{path.name}: key '{kind}' must be an object with a 'device' name")
        settings = entry.get("settings", {})
        if not isinstance(settings, dict):
            raise ProfileError(f"{path.name}: key '{kind}.settings' must be an object")
        devices[kind] = DeviceChoice(entry["device"], dict(settings))
    instant = doc.get("instant", False)
    if not isinstance(instant, bool):
        raise ProfileError(f"{path.name}: key 'instant' must be true or false")
    session = doc.get("session", {})
    if not isinstance(session, dict):
        raise ProfileError(f"{path.name}: key 'session' must be an object")
    for key in ("angle_sensor_sigma_arcmin", "angle_zero_sigma_arcmin"):
        angle = session.get(key)
        if angle is not None and (isinstance(angle, bool) or not isinstance(angle, (int, float)) or not angle > 0):
            raise ProfileError(f"{path.name}: key 'session.{key}' must be a positive number "
                               f"(the stand's angle sensors, 1-sigma), got {angle!r}")
    return Profile(str(doc.get("profile", path.stem)), devices, instant, session, str(doc.get("description", "")))
