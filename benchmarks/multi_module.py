"""Several modules in one run (issue 17): accuracy against the joint bound, and speed.

Accuracy: per seed, an 8-module session on one stand (each module its own random errors
and lever-arm error, evenly round the platter; table4-exp1's stand and law, 1 kHz,
15 mg, level reading 0.5'). Every module's filter runs once; the sessions of 1, 2, 4
and 8 modules are its first 1, 2, 4, 8 modules (a fixture with 8 slots, partly filled),
each fused on its own and compared with the truth and with the joint Cramér–Rao bound
of exactly those modules (estimator/multi/bound.py). Per parameter: RMS(error/bound)
and RMS(error/sigma), pooled over the seeds and, for a module's own parameters, over
the session's modules.

Speed: one 8-module session of 100 s at 1 kHz from its files through
`calibrate_session` in 2 processes (what `triadcal calibrate DIR --method dynamic`
runs), and the live joint estimate (SessionCalibrator, all 8 filters in one process)
fed in 10 ms chunks.

    nice .venv/bin/python benchmarks/multi_module.py --seeds 20
    nice .venv/bin/python benchmarks/multi_module.py --seeds 40 --first-seed 20 --sizes 1 --skip-speed

Every seed has one level reading, which every session size of that seed shares, and on
which dlambda2 and each module's gamma_y, gamma_z lean (docs/multi_module.md section 2):
the table's last line gives those readings' own RMS(error/sigma), the share of an excess
in those rows that is the seeds' draw and not the filter.
"""
from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from multiprocessing import Pool
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per worker process
import numpy as np  # noqa: E402

from triadcal.estimator.dynamic import DynamicOptions  # noqa: E402
from triadcal.estimator.dynamic.layout import PARAMETERS  # noqa: E402
from triadcal.estimator.model import ARCMIN  # noqa: E402
from triadcal.estimator.multi.bound import bounds_as_added  # noqa: E402
from triadcal.estimator.multi.joint import (  # noqa: E402
    SessionCalibrator,
    calibrate_session,
    combine,
    module_pass_blocks,
)
from triadcal.estimator.multi.session import read_session, write_session  # noqa: E402
from triadcal.estimator.multi.simulate import evenly, simulate_session  # noqa: E402
from triadcal.estimator.simulate import preset, with_overrides  # noqa: E402

OWN = PARAMETERS[3:]   # a module's own; the first three are the stand's


def _whole(run):
    return lambda: iter([(run.t, run.angles_rad, run.outputs)])


def one_seed(job):
    """Normalised errors of every session size of one seed: {n: {param: [(err/bound, err/sigma), ...]}},
    and under "level" the seed's level reading's error/sigma."""
    name, rate_hz, seed, sizes = job
    base = _base(name, rate_hz)
    sim = simulate_session(base, evenly(base, max(sizes)), np.random.default_rng(1000 + seed))
    options = DynamicOptions()
    passes = [module_pass_blocks(s, run.meta, _whole(run), options) for s, run in sim.runs.items()]
    bounds = bounds_as_added(list(sim.configs.values()), sum_rate_hz=100.0)
    metas = [run.meta for run in sim.runs.values()]
    level = metas[0].level_check
    out = {"level": (level.delta_psi_minus_delta_lambda2_arcmin - base.truth.stand.level_check / ARCMIN)
                    / level.sigma_arcmin}
    for n in sizes:
        joint = combine(metas[:n], passes[:n], options)
        rows: dict[str, list[tuple[float, float]]] = {p: [] for p in PARAMETERS}
        for k, (serial, result) in enumerate(joint.modules.items()):
            truth, values, sigma = sim.truths[serial].flat(), result.flat(), result.flat_sigma()
            for p in (PARAMETERS if k == 0 else OWN):   # the stand once per session
                err = values[p] - truth[p]
                rows[p].append((err / bounds[n - 1][k].sigma[p], err / sigma[p]))
        out[n] = rows
    return out


def accuracy(args) -> None:
    """Prints the table after half the seeds (a long run's interim figures) and after all of them."""
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [(args.preset, args.rate_hz, seed, args.sizes) for seed in seeds]
    start = time.perf_counter()
    per_seed = []
    with Pool(args.processes) as pool:
        for result in pool.imap(one_seed, jobs):
            per_seed.append(result)
            if len(per_seed) in (args.seeds // 2, args.seeds):
                print(accuracy_table(args, per_seed, time.perf_counter() - start), flush=True)


def accuracy_table(args, per_seed, wall_s: float) -> str:
    sizes = args.sizes
    lines = [f"accuracy: seeds {args.first_seed}..{args.first_seed + len(per_seed) - 1} of {args.preset} "
             f"({args.rate_hz:g} Hz, 15 mg, 10 s still + 90 s, level 0.5'), "
             f"sessions of {', '.join(map(str, sizes))} modules; {wall_s:.0f} s wall",
             "", "| parameter | " + " | ".join(f"N={n} RMS/CRLB | N={n} RMS(err/sigma)" for n in sizes) + " |",
             "|---|" + "---|---|" * len(sizes)]
    worst = {n: 0.0 for n in sizes}
    for p in PARAMETERS:
        cells = []
        for n in sizes:
            pairs = np.array([pair for seed in per_seed for pair in seed[n][p]])
            ratio, honest = np.sqrt(np.mean(pairs**2, axis=0))
            worst[n] = max(worst[n], ratio)
            cells += [f"{ratio:.2f}", f"{honest:.2f}"]
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    level = np.sqrt(np.mean([seed["level"] ** 2 for seed in per_seed]))
    lines += ["", "worst RMS/CRLB per size: " + ", ".join(f"N={n}: {worst[n]:.2f}" for n in sizes)
              + " (target <= 1.3; stand rows: one error per seed, own rows: N per seed)",
              f"the seeds' level readings: RMS(error/sigma) {level:.2f} (dlambda2, gamma_y, gamma_z lean on them)"]
    return "\n".join(lines)


def _cpu() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _base(name: str, rate_hz: float):
    return with_overrides(preset(name, np.random.default_rng(0)), sample_rate_hz=rate_hz)


def speed(args) -> str:
    base = _base(args.preset, args.rate_hz)
    sim = simulate_session(base, evenly(base, 8), np.random.default_rng(7))
    with tempfile.TemporaryDirectory() as folder:
        write_session(folder, sim.runs)
        session = read_session(Path(folder))
        wall, cpu = time.perf_counter(), _cpu()
        calibrate_session(session, processes=args.processes)
        wall, cpu = time.perf_counter() - wall, _cpu() - cpu
    duration = next(iter(sim.runs.values())).duration_s
    live = SessionCalibrator({s: r.meta for s, r in sim.runs.items()}, DynamicOptions(refine=False))
    run = sim.runs["SN-1"]
    chunk = int(round(0.01 * run.sample_rate_hz))
    times = []
    for start in range(0, run.samples, chunk):
        stop = start + chunk
        t0 = time.perf_counter()
        live.update(run.t[start:stop], run.angles_rad[start:stop],
                    {s: r.outputs[start:stop] for s, r in sim.runs.items()})
        times.append(time.perf_counter() - t0)
    times_ms = np.array(times) * 1e3
    return "\n".join([
        f"speed: 8 modules x {duration:.0f} s at {run.sample_rate_hz:.0f} Hz, load average "
        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores",
        f"  calibrate_session from the files, {args.processes} processes: {wall:.1f} s wall "
        f"({8 * duration / wall:.1f}x real time for the 8 runs, {duration / wall:.1f}x for the session), "
        f"{cpu:.1f} s CPU (target <= 20 s wall)",
        f"  live joint estimate, 8 filters in one process, 10 ms chunks: mean {times_ms.mean():.2f} ms, "
        f"p99 {np.percentile(times_ms, 99):.2f} ms, max {times_ms.max():.1f} ms per chunk "
        f"({10 / times_ms.mean():.1f}x real time)"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 4, 8], help="session sizes (1 2 4 8)")
    parser.add_argument("--preset", default="table4-exp1")
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="sample rate (1000; lower for a quick look)")
    parser.add_argument("--skip-accuracy", action="store_true")
    parser.add_argument("--skip-speed", action="store_true")
    args = parser.parse_args()
    if not args.skip_accuracy:
        accuracy(args)
    if not args.skip_speed:
        print(speed(args), flush=True)


if __name__ == "__main__":
    main()
