"""Time the command line's start: `triadcal --version` and `--help` against a bare Python start.

Each figure is the median of --runs fresh processes (after one warm-up, which writes the byte code).
With --against COMMIT, the same for that commit's code: checked out into a temporary worktree and
imported from there ahead of the editable install (a staging folder maps its app/, estimator/,
plugins/ and resources/ into a `triadcal` package, as the install maps this checkout's).
Run by hand: .venv/bin/python benchmarks/cli_start.py [--against COMMIT]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_FOLDERS = ("app", "estimator", "plugins", "resources")
COMMANDS = {"python -c pass": ["-c", "pass"],
            "triadcal --version": ["-m", "triadcal", "--version"],
            "triadcal --help": ["-m", "triadcal", "--help"]}


def median_start_s(args: list[str], runs: int, env: dict[str, str], cwd: Path) -> float:
    def once() -> float:
        start = time.perf_counter()
        subprocess.run([sys.executable, *args], env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start

    once()
    return statistics.median(once() for _ in range(runs))


def measure(label: str, runs: int, env: dict[str, str], cwd: Path) -> None:
    times = {name: median_start_s(args, runs, env, cwd) for name, args in COMMANDS.items()}
    bare = times["python -c pass"]
    print(f"{label}, median of {runs}:")
    for name, seconds in times.items():
        print(f"  {name:<20} {seconds:.3f} s  ({seconds / bare:.1f}x a bare start)")


def stage(checkout: Path, folder: Path) -> Path:
    """A folder holding a `triadcal` package made of `checkout`'s folders, for PYTHONPATH."""
    package = folder / "triadcal"
    package.mkdir()
    for entry in (checkout / "triadcal").iterdir():
        (package / entry.name).symlink_to(entry)
    for name in PACKAGE_FOLDERS:
        (package / name).symlink_to(checkout / name)
    return folder


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="processes per figure (default 10)")
    parser.add_argument("--against", metavar="COMMIT", help="also time this commit's command line")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as scratch:
        # Started away from the checkout, so that its root on sys.path shadows nothing.
        cwd = Path(scratch)
        measure("this checkout", args.runs, dict(os.environ), cwd)
        if args.against:
            worktree = cwd / "worktree"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(worktree),
                            args.against], check=True)
            try:
                (cwd / "staged").mkdir()
                env = dict(os.environ, PYTHONPATH=str(stage(worktree, cwd / "staged")))
                imported = subprocess.run([sys.executable, "-c", "import triadcal.app.cli as c; print(c.__file__)"],
                                          env=env, cwd=cwd, check=True, capture_output=True, text=True).stdout
                if not imported.startswith(str(cwd / "staged")):
                    raise SystemExit(f"{args.against}'s code is not what runs: {imported}")
                measure(f"commit {args.against}", args.runs, env, cwd)
            finally:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(worktree)], check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
