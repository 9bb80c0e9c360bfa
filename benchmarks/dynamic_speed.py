"""Speed of the dynamic method (issue 4): a 100 s run at 1 kHz, whole and streamed.

Prints the wall time and real-time factor of the live filter over the whole file, of
the full result (live filter + refinement pass), and the cost of one 10 ms streaming
chunk (targets: live >= 50x real time, i.e. <= 2 s; a 10 ms chunk < 2 ms).

    .venv/bin/python benchmarks/dynamic_speed.py
"""
from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # the filter is single-threaded; so is the timing
import numpy as np  # noqa: E402

from triadcal.estimator.dynamic import DynamicCalibrator, DynamicOptions, calibrate_dynamic  # noqa: E402
from triadcal.estimator.simulate import preset, simulate, with_overrides  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--step-hz", type=float, default=DynamicOptions().step_hz)
    parser.add_argument("--repeat", type=int, default=3, help="best of N for the whole-file timings")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(0)
    sim = simulate(with_overrides(preset("table4-exp1", rng), sample_rate_hz=args.rate_hz), rng)
    run = sim.run
    live_options = DynamicOptions(step_hz=args.step_hz, refine=False)
    full_options = DynamicOptions(step_hz=args.step_hz)
    print(f"run: {run.duration_s:.0f} s at {args.rate_hz:g} Hz ({run.samples} samples), filter steps at "
          f"{args.step_hz:g} Hz")

    def best(fn):
        """Best wall and CPU time of N runs (CPU time shows the cost when other work loads the machine)."""
        wall, cpu = [], []
        for _ in range(args.repeat):
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        return min(wall), min(cpu)

    def live():
        DynamicCalibrator(run.meta, live_options).update(run.t, run.angles_rad, run.outputs)

    for label, fn in (("live filter, whole file:     ", live),
                      ("live + refinement (result()):", lambda: calibrate_dynamic(run, full_options))):
        wall, cpu = best(fn)
        print(f"{label} {wall:6.2f} s wall ({run.duration_s / wall:5.1f}x real time), {cpu:6.2f} s CPU "
              f"({run.duration_s / cpu:5.1f}x)")
    print("(target: the live filter >= 50x real time)")

    chunk = int(round(0.010 * args.rate_hz))
    cal = DynamicCalibrator(run.meta, full_options)
    costs, cpu = [], time.process_time()
    for start in range(0, run.samples, chunk):
        stop = start + chunk
        t0 = time.perf_counter()
        cal.update(run.t[start:stop], run.angles_rad[start:stop], run.outputs[start:stop])
        costs.append(time.perf_counter() - t0)
    cpu = (time.process_time() - cpu) / len(costs) * 1e3
    ms = np.array(costs) * 1e3
    print(f"10 ms chunks ({chunk} samples, {len(ms)} updates): wall mean {ms.mean():.3f} ms, median "
          f"{np.median(ms):.3f} ms, 99th percentile {np.percentile(ms, 99):.3f} ms, max {ms.max():.3f} ms; "
          f"CPU mean {cpu:.3f} ms (target < 2 ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
