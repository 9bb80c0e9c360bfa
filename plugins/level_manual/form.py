"""The manual level entry: validation shared by the wizard's dialog and the text form.

The operator reads dpsi - dlambda2 off a spirit level or a quadrant with the stand at
lambda1 = 90 deg, lambda2 = 0 (METHOD.md section 5) and types the reading and its
1-sigma, both in arcmin.
"""
from __future__ import annotations

import math
from collections.abc import Callable

from triadcal.estimator.model import LevelCheck

VALUE_LABEL = "level reading dpsi - dlambda2 (arcmin)"
SIGMA_LABEL = "its 1-sigma (arcmin)"
MAX_READING_ARCMIN = 600.0  # 10 deg: beyond that the stand is not levelled at all


def parse_level_entry(value_text: str, sigma_text: str) -> LevelCheck:
    """The reading from the two fields' texts; ValueError names the field and the problem."""
    value = _number(value_text, VALUE_LABEL)
    sigma = _number(sigma_text, SIGMA_LABEL)
    return level_check(value, sigma)


def level_check(value_arcmin: float, sigma_arcmin: float) -> LevelCheck:
    if not abs(value_arcmin) <= MAX_READING_ARCMIN:
        raise ValueError(f"{VALUE_LABEL}: {value_arcmin:g} is beyond +-{MAX_READING_ARCMIN:g} arcmin; "
                         "level the stand first")
    if not sigma_arcmin > 0 or not math.isfinite(sigma_arcmin):
        raise ValueError(f"{SIGMA_LABEL}: must be a positive number, got {sigma_arcmin:g}")
    return LevelCheck(float(value_arcmin), float(sigma_arcmin))


def _number(text: str, label: str) -> float:
    try:
        value = float(str(text).strip().replace(",", "."))
    except ValueError:
        raise ValueError(f"{label}: not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{label}: not a finite number: {text!r}")
    return value


def prompt_level(ask: Callable[[str], str] = input, tell: Callable[[str], None] = print,
                 default_sigma_arcmin: float = 0.5) -> LevelCheck:
    """The non-GUI form: asks for both fields until they are valid (an empty sigma keeps the default)."""
    while True:
        value = ask(f"{VALUE_LABEL}: ")
        sigma = ask(f"{SIGMA_LABEL} [{default_sigma_arcmin:g}]: ").strip() or str(default_sigma_arcmin)
        try:
            return parse_level_entry(value, sigma)
        except ValueError as exc:
            tell(f"error: {exc}")
