"""Big runs (issue 14): time and peak memory of `import`, dynamic `calibrate` and `simulate` of a long 1 kHz run.

Writes a run of --minutes at 1 kHz (the seed's table4-exp1 law, 100 s, repeated end to end
with fresh noise: the law starts and ends at rest), as a text recording for `import` and
as a run file for `calibrate --method dynamic`, and has `simulate` write a run as long; runs
each command in its own process and prints its wall time and peak resident memory (the
child's maxrss from wait4). Targets: peak memory under 500 MB for each, time linear in the
run's length.

With --sparse-gb N (issue 25) it instead gives `calibrate` (static and dynamic) two runs that
hold N GB of NUL bytes, as a sparse or truncated file does, with a valid sidecar: one all NUL
bytes (`truncate -s NG`), one with 100 s of real rows before them. Targets: each refused in one
line naming the file, with peak memory under 500 MB.

    .venv/bin/python benchmarks/big_run.py --minutes 20     # quick, for the linearity check
    .venv/bin/python benchmarks/big_run.py                  # 3 hours: 10.8 M rows
    .venv/bin/python benchmarks/big_run.py --sparse-gb 2    # a sparse file's NUL bytes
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

from triadcal.estimator.jsonfile import write_json
from triadcal.estimator.runfile import RunWriter, sidecar_path, write_run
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


def run_child(args: list[str]) -> tuple[float, float, float, int, str]:
    """Wall time (s), CPU time (s), peak resident memory (MB), exit status and stderr of one triadcal
    command in its own process (CPU time shows the cost when other work loads the machine)."""
    start = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        child = subprocess.Popen([sys.executable, "-m", "triadcal", *args], stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(child.pid, 0)
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    return (time.perf_counter() - start, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0,
            os.waitstatus_to_exitcode(status), stderr)


def measure(args: list[str]) -> tuple[float, float, float]:
    """Wall time (s), CPU time (s) and peak memory (MB) of a triadcal command that must succeed."""
    seconds, cpu, peak_mb, status, _ = run_child(args)
    if status != 0:
        raise SystemExit(f"triadcal {' '.join(args)} failed with status {status}")
    return seconds, cpu, peak_mb


def write_sparse_runs(folder: Path, gigabytes: float) -> list[Path]:
    """Two runs with a valid sidecar and `gigabytes` of NUL bytes (a hole: no disk): all of the
    file, and after the rows of the seed's 100 s law."""
    rng = np.random.default_rng(0)
    real = simulate(preset("table4-exp1", rng), rng).run
    size = int(gigabytes * (1 << 30))
    runs = [folder / "sparse.csv", folder / "rows-then-sparse.csv"]
    write_run(runs[1], real)
    write_json(sidecar_path(runs[0]), real.meta.to_json())
    runs[0].touch()
    for run in runs:
        with open(run, "r+b") as out:
            out.truncate(out.seek(0, os.SEEK_END) + size)
    return runs


def sparse_cases(folder: Path, gigabytes: float) -> int:
    """calibrate, static and dynamic, on each sparse run: refused in one line, in bounded memory."""
    print(f"{'command':<44} {'wall s':>7} {'peak MB':>8}  target: refused in one line, < 500 MB")
    failed = 0
    for run in write_sparse_runs(folder, gigabytes):
        for method in ("static", "dynamic"):
            seconds, _, peak_mb, status, stderr = run_child(["calibrate", str(run), "--method", method])
            lines = stderr.strip().splitlines()
            met = status == 2 and len(lines) == 1 and run.name in lines[0] and peak_mb < 500
            failed += not met
            print(f"{'calibrate ' + run.name + ' --method ' + method:<44} {seconds:7.1f} {peak_mb:8.0f}  "
                  f"{'met' if met else 'NOT met'}: status {status}, {lines[-1] if lines else 'nothing on stderr'}")
    return 1 if failed else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=180.0, help="length of the run (default 180: 10.8 M rows)")
    parser.add_argument("--folder", type=Path, help="where to write the inputs (default: a temporary folder)")
    parser.add_argument("--sparse-gb", type=float, metavar="N",
                        help="instead: runs holding N GB of NUL bytes, each to be refused in bounded memory")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(dir=args.folder) as tmp:
        folder = Path(tmp)
        if args.sparse_gb is not None:
            return sparse_cases(folder, args.sparse_gb)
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
            "simulate, as long": ["simulate", "--preset", "table4-exp1", "--still-s", "10",
                                  "--oscillation-s", f"{max(1.0, args.minutes * 60 - 10):g}",
                                  "--out", str(folder / "simulated")],
        }
        for name, command in commands.items():
            seconds, cpu, peak_mb = measure(command)
            print(f"{name:<28} {seconds:8.1f} {cpu:8.1f} {cpu / rows * 1e6:10.1f} {peak_mb:8.0f}  "
                  f"{'met' if peak_mb < 500 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
