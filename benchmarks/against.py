"""Another commit's code, to measure beside this checkout's in the same run (the machine's speed drifts
from day to day, so only a ratio taken in one run says how a change moved a figure).

    with older_code("aae9da6", scratch) as env:
        subprocess.run([sys.executable, script, ...], env=env, cwd=scratch)

The commit is checked out into a temporary worktree and imported from there ahead of the editable
install: a staging folder maps its app/, estimator/, plugins/ and resources/ into a `triadcal`
package, as the install maps this checkout's. Start the processes away from the checkout (cwd), so
that its root on sys.path shadows nothing.
"""
from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_FOLDERS = ("app", "estimator", "plugins", "resources")


def stage(checkout: Path, folder: Path) -> Path:
    """A folder holding a `triadcal` package made of `checkout`'s folders, for PYTHONPATH."""
    package = folder / "triadcal"
    package.mkdir(parents=True)
    for entry in (checkout / "triadcal").iterdir():
        (package / entry.name).symlink_to(entry)
    for name in PACKAGE_FOLDERS:
        (package / name).symlink_to(checkout / name)
    return folder


@contextmanager
def older_code(commit: str, scratch: Path) -> Iterator[dict[str, str]]:
    """The environment whose Python imports `commit`'s triadcal; checked to be the code that runs."""
    worktree = scratch / "worktree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(worktree), commit],
                   check=True)
    try:
        env = dict(os.environ, PYTHONPATH=str(stage(worktree, scratch / "staged")))
        imported = subprocess.run([sys.executable, "-c", "import triadcal.app as a; print(a.__file__)"],
                                  env=env, cwd=scratch, check=True, capture_output=True, text=True).stdout
        if not imported.startswith(str(scratch / "staged")):
            raise SystemExit(f"{commit}'s code is not what runs: {imported}")
        yield env
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(worktree)], check=True)
