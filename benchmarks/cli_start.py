"""Time the command line's start: `triadcal --version` and `--help` against a bare Python start.

Each figure is the median of --runs fresh processes (after one warm-up, which writes the byte code).
With --against COMMIT, the same for that commit's code (benchmarks/against.py).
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

from against import older_code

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
            with older_code(args.against, cwd) as env:
                measure(f"commit {args.against}", args.runs, env, cwd)
    return 0


if __name__ == "__main__":
    sys.exit(main())
