"""Accuracy of the dynamic gyro method against its Cramér–Rao bound (issue 27).

Per seed: a simulated IMU (estimator/gyro/simulate.py, a MEMS gyro drawn by random_gyro) on the
Table 4 stand (table4-exp1's module, lever arm and levelling, angle sensors' zeros drawn from 2')
with the seed's harmonic law, its angles lagging by an offset drawn in 0-20 ms and its clock
drifting by +-200 ppm, at a site. The accelerometers' dynamic filter gives the timing and stand,
the gyro's estimator its parameters (estimator/gyro/dynamic.py); the bound is
estimator/gyro/crlb.py's for the same configuration, the accelerometers' bound its prior.

Per parameter: RMS(error / CRLB) and RMS(error / sigma) over the seeds; pooled over all 21.
Targets: pooled RMS/CRLB <= 1.15, each parameter's <= 1.5, and RMS(error/sigma) within 0.1 of
RMS/CRLB (pooled).

    .venv/bin/python benchmarks/gyro_accuracy.py --seeds 20 --workers 2
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from multiprocessing import get_context

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per worker process
import numpy as np  # noqa: E402

from triadcal.estimator.crlb import cramer_rao  # noqa: E402
from triadcal.estimator.dynamic import calibrate_dynamic  # noqa: E402
from triadcal.estimator.gyro.crlb import gyro_cramer_rao  # noqa: E402
from triadcal.estimator.gyro.dynamic import calibrate_gyro_dynamic  # noqa: E402
from triadcal.estimator.gyro.model import Site  # noqa: E402
from triadcal.estimator.gyro.results import flat  # noqa: E402
from triadcal.estimator.gyro.simulate import GyroSimulation, random_gyro, simulate_imu  # noqa: E402
from triadcal.estimator.simulate import drawn_stand, preset, with_overrides  # noqa: E402

SITE = Site(latitude_deg=55.75, zeta_azimuth_deg=30.0)
POOLED_TARGET, EACH_TARGET, SIGMA_AGREEMENT = 1.15, 1.5, 0.1


def one_seed(job: tuple[int, float]) -> dict[str, tuple[float, float, float]]:
    """Per parameter: (error, reported sigma, bound)."""
    seed, rate_hz = job
    rng = np.random.default_rng(seed)
    config = preset("table4-exp1", rng)
    config = dataclasses.replace(config, truth=dataclasses.replace(config.truth, stand=drawn_stand(rng, 2.0, 2.0)),
                                 sample_rate_hz=rate_hz)
    config = with_overrides(config, angle_offset_ms=rng.uniform(0.0, 20.0), clock_drift_ppm=rng.uniform(-200, 200))
    gyro = GyroSimulation(random_gyro(rng), site=SITE)
    imu = simulate_imu(config, gyro, rng)
    accel = calibrate_dynamic(imu.run.run)
    result = calibrate_gyro_dynamic(imu.run, accel).result
    bound = gyro_cramer_rao(config, gyro, cramer_rao(config))
    estimate, truth, sigma = flat(result.params), flat(imu.truth), flat(result.sigma())
    rows = {}
    for name in estimate:
        crlb = bound.sigma[name]
        rows[name] = (estimate[name] - truth[name], sigma[name], np.nan if crlb is None else crlb)
    return rows


def summarise(runs: list[dict[str, tuple[float, float, float]]]) -> tuple[dict[str, tuple[float, float]], float, float]:
    """Per parameter (RMS/CRLB, RMS(error/sigma)), and both pooled."""
    table = {}
    by_bound, by_sigma = [], []
    for name in runs[0]:
        e, s, b = (np.array([r[name][k] for r in runs]) for k in range(3))
        by_bound.append(e / b)
        by_sigma.append(e / s)
        table[name] = (float(np.sqrt(np.mean((e / b) ** 2))), float(np.sqrt(np.mean((e / s) ** 2))))
    return table, float(np.sqrt(np.mean(np.square(by_bound)))), float(np.sqrt(np.mean(np.square(by_sigma))))


def render(runs: list[dict[str, tuple[float, float, float]]], rate_hz: float) -> tuple[str, bool]:
    table, pooled_bound, pooled_sigma = summarise(runs)
    lines = [f"{len(runs)} seeds, {rate_hz:g} Hz, gyro noise 0.1 deg/s per sample", "",
             "| parameter | mean CRLB | mean sigma | RMS/CRLB | RMS(err/sigma) |", "|---|---|---|---|---|"]
    for name, (rms_bound, rms_sigma) in table.items():
        bound = np.mean([r[name][2] for r in runs])
        sigma = np.mean([r[name][1] for r in runs])
        lines.append(f"| {name} | {bound:.3g} | {sigma:.3g} | {rms_bound:.2f} | {rms_sigma:.2f} |")
    lines.append(f"| pooled | | | {pooled_bound:.2f} | {pooled_sigma:.2f} |")
    worst = max(table, key=lambda n: table[n][0])
    met = (pooled_bound <= POOLED_TARGET and table[worst][0] <= EACH_TARGET
           and abs(pooled_sigma - pooled_bound) <= SIGMA_AGREEMENT)
    lines += ["", f"pooled RMS/CRLB {pooled_bound:.2f} (target <= {POOLED_TARGET}), largest {table[worst][0]:.2f} "
              f"({worst}, target <= {EACH_TARGET}), RMS(err/sigma) {pooled_sigma:.2f} (within {SIGMA_AGREEMENT} "
              f"of RMS/CRLB): {'met' if met else 'NOT met'}"]
    return "\n".join(lines), met


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="sample rate (default 1000)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    jobs = [(seed, args.rate_hz) for seed in range(args.seeds)]
    with get_context("spawn").Pool(max(1, args.workers)) as pool:
        runs = pool.map(one_seed, jobs)
    text, met = render(runs, args.rate_hz)
    print(text)
    print(f"{time.perf_counter() - start:.0f} s with {args.workers} workers")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
