"""Files rendered by matplotlib (the report's PDF, a study's figure, the history's drift plot), written
whole through the atomic writer, with one line for whatever stops the write and no partial file left
behind."""
from __future__ import annotations

import errno
import shutil
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from .atomic import WriteError, atomic_open

_DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


def write_rendered(path: str | Path, render: Callable[[IO[bytes]], Any]) -> Path:
    """`render(out)` writes the file's bytes into the temporary that becomes `path`.

    A backend meets a full disk in its own way (matplotlib's PDF backend, flushing its zlib stream
    after the failed write, raises zlib.error), so any OSError, zlib.error or ValueError becomes one
    WriteError, told from the OSError underneath when there is one.
    """
    path = Path(path)
    try:
        with atomic_open(path, "wb") as out:
            render(out)
    except (OSError, zlib.error, ValueError) as exc:  # a WriteError of atomic_open is a ValueError
        raise WriteError(f"cannot write {path}: {_reason(path, exc)}") from None
    return path


def _reason(path: Path, exc: BaseException) -> str:
    chain: list[BaseException] = []
    cause: BaseException | None = exc
    while cause is not None and cause not in chain:
        chain.append(cause)
        cause = cause.__cause__ or cause.__context__
    system = next((e for e in chain if isinstance(e, OSError)), None)
    if system is None:
        return str(exc)
    if system.errno in _DISK_FULL:
        return f"no space left on the device{_free(path.parent)}"
    reason = system.strerror or str(system)
    return reason[:1].lower() + reason[1:]


def _free(folder: Path) -> str:
    existing = next((p for p in (folder, *folder.parents) if p.exists()), folder)
    try:
        return f" (free {shutil.disk_usage(existing).free // 10**6} MB)"
    except OSError:
        return ""
