"""Every file the program writes goes through here: written whole or not at all, never onto an input.

A file is written to a temporary file in the same folder, flushed, fsynced and renamed
into place (os.replace is atomic on one file system), so a full disk or a crash leaves
the old file or none, never a truncated one. Failures raise WriteError naming the path
and the reason, in one line.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from .errors import InputError


class WriteError(InputError):
    """A file that cannot be written where asked; the message names the path and why."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp creates 0600 files; a written file gets the permissions open() would give it.
_FILE_MODE = 0o666 & ~_umask()


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _nearest_existing(folder: Path) -> Path:
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def check_writable(path: str | Path, *, inputs: Iterable[str | Path] = (), what: str = "") -> Path:
    """Check, before any work, that `path` can be written and is none of `inputs`; returns it.

    Probes the folder with a temporary file, so it holds also as root and on read-only mounts.
    """
    path = Path(path)
    label = f"{what} {path}" if what else str(path)
    for source in inputs:
        if _same_file(path, Path(source)):
            raise WriteError(f"{label}: is one of the inputs ({Path(source).name}); choose another file")
    if path.is_dir():
        raise WriteError(f"{label}: is a directory; name a file")
    folder = _nearest_existing(path.parent)
    if not folder.is_dir():
        raise WriteError(f"{label}: {folder} is not a directory")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".triadcal-probe-")
    except OSError as exc:
        raise WriteError(f"{label}: cannot write in {folder} ({_reason(exc)})") from None
    os.close(fd)
    os.unlink(probe)
    return path


def _same_file(a: Path, b: Path) -> bool:
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return a.resolve() == b.resolve()


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", **open_args: Any) -> Iterator[IO[Any]]:
    """`with atomic_open(path) as out: out.write(...)`: the file appears whole when the block ends.

    On any failure (an exception in the block, a full disk) the temporary file is removed,
    an existing file at `path` is left as it was, and an OSError becomes a WriteError.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode 'w' or 'wb', not {mode!r}")
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise WriteError(f"{path}: cannot write ({_reason(exc)})") from None
    try:
        os.fchmod(fd, _FILE_MODE)
        with os.fdopen(fd, mode, **open_args) as out:
            yield out
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise WriteError(f"{path}: not written ({_reason(exc)})") from None
        raise


def copy_file(source: str | Path, target: str | Path) -> Path:
    """`source`'s bytes at `target`, written atomically (a copy_function for shutil.copytree)."""
    with open(source, "rb") as src, atomic_open(target, "wb") as out:
        shutil.copyfileobj(src, out)
    return Path(target)


def write_text(path: str | Path, text: str) -> Path:
    path = Path(path)
    with atomic_open(path) as out:
        out.write(text)
    return path
