"""JSON documents on disk, with one-line errors that name the file."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from .atomic import WriteError, write_text


def read_json(path: str | Path, error: type[Exception], missing: str = "no such file") -> Any:
    """The parsed document; raises `error` naming the file when it is missing or not JSON."""
    path = Path(path)
    if not path.exists():
        raise error(f"{path}: {missing}")
    try:
        return json.loads(path.read_text())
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
