"""Accuracy of the dynamic method against the Cramér–Rao bound (issue 4).

For each preset and seed: simulate a run, calibrate it with the dynamic method and
compare with the truth. Per parameter it prints the RMS error, the mean reported sigma,
the bound, RMS/bound, the RMS of the normalised errors (error / reported sigma) and the
seed's Table 4 error on the same settings, for the refined result and the live filter.

    .venv/bin/python benchmarks/dynamic_accuracy.py --seeds 50 --markdown docs/dynamic_accuracy.md
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from multiprocessing import Pool
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per worker process
import numpy as np  # noqa: E402

from triadcal.estimator.crlb import cramer_rao  # noqa: E402
from triadcal.estimator.dynamic import DynamicOptions, calibrate_dynamic  # noqa: E402
from triadcal.estimator.dynamic.layout import PARAMETERS  # noqa: E402
from triadcal.estimator.simulate import preset, simulate  # noqa: E402

# |estimated - set| of the seed's Table 4 (METHOD.md section 7), in deviation units
# (W0 mg, K %, others report units). Zero means the seed's rounding hid the error.
SEED_TABLE4_ERROR = {
    "table4-exp1": dict(delta_psi=0.0, delta_theta_c=0.1, dR_x=1.0, dR_y=0.0, dR_z=0.2, W0_x=0.1, W0_y=0.1,
                        W0_z=0.1, K_x=0.01, K_y=0.002, K_z=0.02, alpha_x=0.2, alpha_y=0.5, beta_x=0.2,
                        beta_z=0.4, gamma_y=0.2, gamma_z=0.5),
    "table4-exp2": dict(delta_psi=0.1, delta_theta_c=0.1, dR_x=0.8, dR_y=0.0, dR_z=0.2, W0_x=0.1, W0_y=0.1,
                        W0_z=0.0, K_x=0.0, K_y=0.0, K_z=0.01, alpha_x=0.0, alpha_y=0.4, beta_x=0.2,
                        beta_z=0.5, gamma_y=0.1, gamma_z=0.4),
}


def deviation_scale(name: str, K_nominal) -> tuple[float, str]:
    """Report unit -> deviation unit (mV -> mg for W0, mV/g -> % for K)."""
    if name.startswith("W0_"):
        return 1e3 / K_nominal["xyz".index(name[-1])], "mg"
    if name in ("K_x", "K_y", "K_z"):
        return 100.0 / K_nominal["xyz".index(name[-1])], "%"
    return 1.0, "mm" if name.startswith("dR_") else "arcmin"


def one_run(job):
    name, seed, step_hz = job
    rng = np.random.default_rng(seed)
    config = preset(name, rng)
    sim = simulate(config, rng)
    result = calibrate_dynamic(sim.run, DynamicOptions(step_hz=step_hz))
    truth = sim.truth.flat()
    live = result.extra["live"]
    rows = {}
    for p in PARAMETERS:
        value, sigma = result.flat()[p], result.flat_sigma()[p]
        rows[p] = (value - truth[p], sigma, live["values"][p] - truth[p], live["sigma"][p])
    return name, rows


def summarise(name, runs, bound, K_nominal):
    """Table rows per parameter: name, unit, RMS error, mean sigma, CRLB, RMS/CRLB, RMS(err/sigma),
    and the last two for the live filter, then the seed's Table 4 error."""
    table = []
    for p in PARAMETERS:
        scale, unit = deviation_scale(p, K_nominal)
        e = np.array([r[p][0] for r in runs]) * scale
        s = np.array([r[p][1] for r in runs]) * scale
        el = np.array([r[p][2] for r in runs]) * scale
        sl = np.array([r[p][3] for r in runs]) * scale
        crlb = bound.sigma[p] * scale
        rms, rms_live = np.sqrt(np.mean(e**2)), np.sqrt(np.mean(el**2))
        table.append((p, unit, rms, s.mean(), crlb, rms / crlb, np.sqrt(np.mean((e / s) ** 2)),
                      rms_live / crlb, np.sqrt(np.mean((el / sl) ** 2)), SEED_TABLE4_ERROR[name].get(p)))
    return table


def render(name, table, seeds, step_hz) -> str:
    pooled = np.sqrt(np.mean([row[5] ** 2 for row in table]))
    pooled_live = np.sqrt(np.mean([row[7] ** 2 for row in table]))
    lines = [f"### {name}: {seeds} seeds, 1 kHz, 15 mg, filter steps at {step_hz:g} Hz",
             "",
             "| parameter | unit | RMS error | mean sigma | CRLB | RMS/CRLB | RMS(err/sigma) | live RMS/CRLB "
             "| live RMS(err/sigma) | seed Table 4 error |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for p, unit, rms, sig, crlb, ratio, norm, ratio_l, norm_l, seed in table:
        lines.append(f"| {p} | {unit} | {rms:.4g} | {sig:.4g} | {crlb:.4g} | {ratio:.2f} | {norm:.2f} | "
                     f"{ratio_l:.2f} | {norm_l:.2f} | {'' if seed is None else f'{seed:g}'} |")
    lines += ["", f"pooled RMS/CRLB: refined {pooled:.3f}, live {pooled_live:.3f}", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["table4-exp1", "table4-exp2"])
    parser.add_argument("--seeds", type=int, default=50, help="runs per preset (default 50)")
    parser.add_argument("--first-seed", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--step-hz", type=float, default=DynamicOptions().step_hz)
    parser.add_argument("--markdown", type=Path, help="also write the tables to this file")
    args = parser.parse_args(argv)

    start = time.perf_counter()
    # Independent noise for each preset: seeds first_seed + 10000 * preset index + k.
    jobs = [(name, args.first_seed + 10000 * i + k, args.step_hz)
            for i, name in enumerate(args.presets) for k in range(args.seeds)]
    with Pool(args.workers) as pool:
        results = pool.map(one_run, jobs)
    out = []
    for name in args.presets:
        config = preset(name, np.random.default_rng(0))
        bound = cramer_rao(config, level_sigma_arcmin=config.imperfections.level_sigma_arcsec / 60.0)
        runs = [rows for n, rows in results if n == name]
        out.append(render(name, summarise(name, runs, bound, config.K_nominal), len(runs), args.step_hz))
    text = "\n".join(out)
    print(text)
    print(f"({len(jobs)} runs in {time.perf_counter() - start:.0f} s on {args.workers} workers)")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
