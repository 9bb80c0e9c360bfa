"""Every file the program writes goes through here: written whole or not at all, never onto an input.

A file is written to a temporary file in the same folder, flushed, fsynced and renamed
into place (os.replace is atomic on one file system), so a full disk or a crash leaves
the old file or none, never a truncated one. Failures raise WriteError naming the path
and the reason, in one line.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import re
import shutil
import socket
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


# Our temporaries end in ".triadcal-<host>-<pid>.tmp": the writer's host (hashed) and process, so the next
# write into the folder can tell a killed writer's leftovers from a live one's and from other programs'.
_OWN_TEMPORARY = re.compile(r"^\..+\.triadcal-(?P<host>[0-9a-f]{6})-(?P<pid>[0-9]+)\.tmp$")


def _host() -> str:
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:6]


def _own_suffix() -> str:
    return f".triadcal-{_host()}-{os.getpid()}.tmp"


def _is_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's live process
        return True
    except OverflowError:
        return False
    return True


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Our own temporaries in `folder` whose writer on this host is gone (killed mid-write), removed;
    never another program's files, another host's or a live writer's. Returns what was removed."""
    removed: list[Path] = []
    host = _host()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _OWN_TEMPORARY.match(entry.name)
        if match is None or match["host"] != host or _is_running(int(match["pid"])):
            continue
        with contextlib.suppress(OSError):
            if entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


# A path and the option (or role) that names it, as messages name it: ("-o", "result.json").
Named = tuple[str, "str | Path"]


def check_writable(path: str | Path, *, inputs: Iterable[str | Path] = (), what: str = "",
                   folder: str | Path | None = None) -> Path:
    """Check, before any work, that `path` can be written and is none of `inputs`; returns it.

    `folder` is the named output folder `path` lies in, made by the write if missing (check_outputs).
    """
    check_outputs([(what, path)], [("", source) for source in inputs],
                  folders=[] if folder is None else [(what, folder)])
    return Path(path)


def check_outputs(outputs: Iterable[Named], inputs: Iterable[Named] = (), *, folders: Iterable[Named] = ()) -> None:
    """The one rule for what a command writes, checked before any work: no output is one of the
    inputs or another output (same path, or the same file by a link), and each can be written.

    `outputs` are files, `folders` the output folders the command makes (a session, a recording);
    a file may lie in a missing folder only inside one of these. Every other output's folder must
    exist: a mistyped folder is one line, never files somewhere unlooked-for (docs/ARCHITECTURE.md).
    """
    files = [(what, Path(path)) for what, path in outputs]
    made = [(what, Path(path)) for what, path in folders]
    sources = [(what, Path(path)) for what, path in inputs]
    written: list[tuple[str, Path]] = []
    for what, path in [*made, *files]:
        label = f"{what} {path}".strip()
        for source_what, source in sources:
            if _same_file(path, source):
                raise WriteError(f"{label}: is one of the inputs ({f'{source_what} {source}'.strip()}); "
                                 "choose another file")
        for other_what, other in written:
            if _same_file(path, other):
                raise WriteError(f"{label}: is also the output {f'{other_what} {other}'.strip()}; "
                                 "give each output its own file")
        written.append((what, path))
    probed: set[Path] = set()
    for what, path in made:
        _check_folder(f"{what} {path}".strip(), path, probed)
    for what, path in files:
        _check_file(f"{what} {path}".strip(), path, [folder for _, folder in made], probed)


def _check_folder(label: str, folder: Path, probed: set[Path]) -> None:
    if folder.exists():
        if not folder.is_dir():
            raise WriteError(f"{label}: is a file, not a folder; name a folder")
        _probe(label, folder, probed)
        return
    parent = folder.parent
    if not parent.is_dir():
        raise WriteError(f"{label}: the folder {parent} does not exist; create it first")
    _probe(label, parent, probed)


def _check_file(label: str, path: Path, made: list[Path], probed: set[Path]) -> None:
    if path.is_dir():
        raise WriteError(f"{label}: is a directory; name a file")
    inside = next((folder for folder in made if path.parent == folder or folder in path.parents), None)
    folder = path.parent
    while not folder.exists() and folder != inside and folder != folder.parent:
        folder = folder.parent
    if not folder.exists():   # the output folder itself, to be made: _check_folder probed its parent
        folder = folder.parent
    elif not folder.is_dir():
        raise WriteError(f"{label}: {folder} is not a directory")
    elif folder != path.parent and inside is None:
        raise WriteError(f"{label}: the folder {path.parent} does not exist; create it first")
    _check_name_length(label, path, folder)
    _probe(label, folder, probed)


def _check_name_length(label: str, path: Path, folder: Path) -> None:
    """A name too long for the file system is found now, not when the work is done."""
    try:
        limit = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    longest = len(f".{path.name}.{'x' * 8}{_own_suffix()}".encode())   # atomic_open's temporary
    if longest > limit:
        raise WriteError(f"{label}: the file name is too long for the file system "
                         f"({len(path.name.encode())} bytes; at most {limit - (longest - len(path.name.encode()))})")


def _probe(label: str, folder: Path, probed: set[Path]) -> None:
    """Probes the folder with a temporary file, so the check holds also as root and on read-only mounts."""
    if folder in probed:
        return
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".triadcal-probe.", suffix=_own_suffix())
    except OSError as exc:
        raise WriteError(f"{label}: cannot write in {folder} ({_reason(exc)})") from None
    os.close(fd)
    os.unlink(probe)
    probed.add(folder)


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
        remove_stale_temporaries(path.parent)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=_own_suffix())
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
