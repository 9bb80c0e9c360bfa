"""Time the scalar fit on imu_tk's Xsens recording, in-process, beside imu_tk's own figure.

The timed call is what imu_tk's calibrateAcc does: static detection (50 s initial still
period, 101-sample window), the sweep of threshold multipliers 2..10 with one fit each,
first 100 samples of each interval. Reading the file is not timed (imu_tk's 0.428 s
excludes it too). Run by hand: .venv/bin/python benchmarks/scalar_speed.py
"""
from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
from triadcal.estimator.runfile import RunData, RunMeta  # noqa: E402
from triadcal.estimator.scalar import calibrate_scalar  # noqa: E402

PEER = ROOT / ".." / "shared" / "peers" / "imu_tk"
IMU_TK_SETTINGS = dict(init_still_s=50.0, window_samples=101, min_dwell_s=1.0, trim_s=0.0, first_samples=100)


def main(repeats: int = 5) -> int:
    if not (PEER / "xsens_acc.txt").exists():
        print(f"peer data not found at {PEER.resolve()}", file=sys.stderr)
        return 1
    peer = json.loads((PEER / "peer_results.json").read_text())
    data = np.loadtxt(PEER / "xsens_acc.txt")
    meta = RunMeta(R_nominal_mm=(0.0, 0.0, 0.0), K_nominal_mV_per_g=(4096.0,) * 3, W0_nominal_mV=(32768.0,) * 3,
                   g_mps2=peer["settings"]["g_m_s2"], output_unit="counts")
    run = RunData(data[:, 0], None, data[:, 1:4], meta)
    calibrate_scalar(run, **IMU_TK_SETTINGS)  # warm-up: imports, caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = calibrate_scalar(run, **IMU_TK_SETTINGS)
        times.append(time.perf_counter() - start)
    ours = statistics.median(times)
    theirs = peer["timings_s"]["calibrateAcc_in_process_median_of_5"]
    print(f"recording: {run.samples} samples; {len(result.extra['dwells'])} dwells at threshold multiplier "
          f"{result.extra['threshold_multiplier']:g}")
    print(f"triadcal scalar (detection + 9-multiplier sweep), median of {repeats}: {ours:.4f} s")
    print(f"imu_tk calibrateAcc (same work, its README):        {theirs:.4f} s")
    print(f"speed-up: {theirs / ours:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
