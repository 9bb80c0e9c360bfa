"""JSON documents on disk, with one-line errors that name the file."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from .atomic import WriteError, write_text
from .errors import InputError

# No value triadcal writes needs more characters (a float's repr has at most 24, a 64-bit count 20);
# a longer number is damage, and one of thousands of digits would trip Python's int-conversion limit.
MAX_NUMBER_CHARS = 64


class _BadNumber(InputError):
    pass


def _number(token: str, convert: Any) -> Any:
    if len(token) > MAX_NUMBER_CHARS:
        raise _BadNumber(f"holds a number of {len(token)} characters ({token[:12]}...)")
    value = convert(token)
    if not math.isfinite(value):
        raise _BadNumber(f"holds the number {token}, beyond the range of a finite number")
    return value


def _constant(token: str) -> Any:
    raise _BadNumber(f"holds the number {token}; triadcal files hold finite numbers only")


def parse_json(text: str) -> Any:
    """A JSON document whose numbers are all finite and of sensible length; ValueError otherwise."""
    return json.loads(text, parse_int=lambda t: _number(t, int), parse_float=lambda t: _number(t, float),
                      parse_constant=_constant)


def read_json(path: str | Path, error: type[Exception], missing: str = "no such file") -> Any:
    """The parsed document; raises `error` naming the file when it is missing, not a regular file
    (a folder, a pipe: reading one would fail or wait forever) or not JSON of finite numbers."""
    path = Path(path)
    if not path.exists():
        raise error(f"{path}: {missing}")
    if path.is_dir():
        raise error(f"{path}: is a directory; name the JSON file")
    if not path.is_file():
        raise error(f"{path}: not a regular file; name the JSON file")
    try:
        return parse_json(path.read_text())
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror or exc})") from None
    except _BadNumber as exc:
        raise error(f"{path.name}: {exc}; correct the file or write it again") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{path.name}: not valid JSON ({exc})") from None
    except RecursionError:
        raise error(f"{path.name}: nested too deeply to be a triadcal file") from None


def write_json(path: str | Path, doc: Any) -> Path:
    """Write `doc` atomically; a NaN or infinity anywhere is refused, naming its key, before any write."""
    bad = first_non_finite(doc)
    if bad is not None:
        raise WriteError(f"{path}: not written: {bad} is not a finite number")
    return write_text(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")


def first_non_finite(doc: Any, where: str = "") -> str | None:
    if isinstance(doc, float) and not math.isfinite(doc):
        return f"key '{where}' ({doc})"
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, (list, tuple)) else ()
    for key, value in items:
        found = first_non_finite(value, f"{where}.{key}" if where and isinstance(key, str) else
                                  f"{where}[{key}]" if where else str(key))
        if found is not None:
            return found
    return None
