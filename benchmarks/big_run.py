"""Big runs (issue 14): time and peak memory of `import` and dynamic `calibrate` on a long 1 kHz run.

Writes a run of --minutes at 1 kHz (the seed's table4-exp1 law, 100 s, repeated end to end
with fresh noise: the law starts and ends at rest), as a text recording for `import` and
as a run file for `calibrate --method dynamic`, then runs each command in its own process
and prints its wall time and peak resident memory (the child's maxrss from wait4).
Targets: peak memory under 500 MB for both, time linear in the run's length.

    .venv/bin/python benchmarks/big_run.py --minutes 20     # quick, for the linearity check
    .venv/bin/python benchmarks/big_run.py                  # 3 hours: 10.8 M rows
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from triadcal.estimator.runfile import RunWriter
from triadcal.estimator.simulate import preset, simulate, with_overrides


def write_inputs(folder: Path, minutes: float) -> tuple[Path, Path, int]:
    """The text recording and the run file of `minutes` at 1 kHz; returns their paths and the row count."""
    rng = np.random.default_rng(0)
    block = simulate(with_overrides(preset("table4-exp1", rng), sample_rate_hz=1000.0), rng).run
    period = block.duration_s + 1e-3
    repeats = max(1, round(minutes * 60 / period))
    text = folder / "recording.txt"
    with open(text, "w") as out, RunWriter(folder / "run.csv", block.meta, with_angles=True) as run:
        out.write("# t wx wy wz lambda1 lambda2\n")
        for k in range(repeats):
            noise = rng.normal(0.0, 15e-3 * 174.0, block.outputs.shape) * (k > 0)
            t, outputs = block.t + k * period, block.outputs + noise
            run.write(t, block.angles_rad, outputs)
            np.savetxt(out, np.column_stack([t, outputs, np.degrees(block.angles_rad)]), fmt="%.6f")
    return text, folder / "run.csv", repeats * block.samples


def measure(args: list[str]) -> tuple[float, float, float]:
    """Wall time (s), CPU time (s) and peak resident memory (MB) of one triadcal command in its own process
    (CPU time shows the cost when other work loads the machine)."""
    start = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-m", "triadcal", *args], stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"triadcal {' '.join(args)} failed with status {child.returncode}")
    return time.perf_counter() - start, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=180.0, help="length of the run (default 180: 10.8 M rows)")
    parser.add_argument("--folder", type=Path, help="where to write the inputs (default: a temporary folder)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(dir=args.folder) as tmp:
        folder = Path(tmp)
        start = time.perf_counter()
        text, run, rows = write_inputs(folder, args.minutes)
        print(f"{rows / 1e6:.2f} M rows ({args.minutes:g} min at 1 kHz): recording {text.stat().st_size / 1e6:.0f} MB, "
              f"run {run.stat().st_size / 1e6:.0f} MB, written in {time.perf_counter() - start:.0f} s")
        print(f"{'command':<28} {'wall s':>8} {'CPU s':>8} {'CPU us/row':>10} {'peak MB':>8}  target < 500 MB")
        commands = {
            "import": ["import", str(text), "--columns", "t_s,wx,wy,wz,lambda1_deg,lambda2_deg", "--unit", "mV",
                       "--R-nominal-mm", "0", "0", "0", "-o", str(folder / "imported.csv")],
            "calibrate --method dynamic": ["calibrate", str(run), "--method", "dynamic",
                                           "-o", str(folder / "dynamic.json")],
        }
        for name, command in commands.items():
            seconds, cpu, peak_mb = measure(command)
            print(f"{name:<28} {seconds:8.1f} {cpu:8.1f} {cpu / rows * 1e6:10.1f} {peak_mb:8.0f}  "
                  f"{'met' if peak_mb < 500 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
