"""Accuracy of the dynamic method against the Cramér–Rao bound (issue 4).

For each preset and seed: simulate a run, calibrate it with the dynamic method and
compare with the truth. Per parameter it prints the RMS error, the mean reported sigma,
the bound, RMS/bound, the RMS of the normalised errors (error / reported sigma) and the
seed's Table 4 error on the same settings, for the refined result and the live filter.

    .venv/bin/python benchmarks/dynamic_accuracy.py --seeds 50 --markdown docs/dynamic_accuracy.md

With --timing (issue 11): table4-exp1 runs whose angles lag by an offset drawn in 0-20 ms
and whose module clock drifts by +-200 ppm (METHOD.md section 9), each calibrated with the
timing estimated (the default) and without (offset and drift held at 0), side by side.

    .venv/bin/python benchmarks/dynamic_accuracy.py --timing --seeds 30

With --warming-C-per-h W: the module warms at W degC/h and x's zero offset moves by
--thermal-slope-mg-per-C (default 0.5); the filter estimates k_T (docs/dynamic.md, the
thermal term), and a second table gives k_T's errors against their sigmas.

    .venv/bin/python benchmarks/dynamic_accuracy.py --presets table4-exp1 --seeds 6 --warming-C-per-h 20

With --trajectory FILE (a trajectory file, e.g. the shortest plan's) every run follows that law
instead of the preset's, and the bound is the law's.

    .venv/bin/python benchmarks/dynamic_accuracy.py --presets table4-exp1 --seeds 30 \
        --trajectory resources/trajectories/shortest-table2-3sigma-segments.json
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per worker process
import numpy as np  # noqa: E402

from triadcal.estimator.atomic import write_text  # noqa: E402
from triadcal.estimator.crlb import cramer_rao  # noqa: E402
from triadcal.estimator.dynamic import DynamicOptions, calibrate_dynamic  # noqa: E402
from triadcal.estimator.dynamic.layout import PARAMETERS, THERMAL_NAMES, TIMING_NAMES  # noqa: E402
from triadcal.estimator.simulate import preset, simulate, with_overrides  # noqa: E402
from triadcal.estimator.trajectory_file import load_trajectory  # noqa: E402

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
    if name in TIMING_NAMES:
        return 1.0, name.rsplit("_", 1)[1]
    return 1.0, "mm" if name.startswith("dR_") else "arcmin"


def preset_on(name, rng, trajectory):
    """The preset, following the trajectory file when one is given."""
    config = preset(name, rng)
    return config if trajectory is None else replace(config, trajectory=load_trajectory(trajectory))


def one_run(job):
    name, seed, step_hz, warming_C_per_h, slope_mg_per_C, trajectory = job
    rng = np.random.default_rng(seed)
    config = preset_on(name, rng, trajectory)
    slopes = (slope_mg_per_C * 1e-3 * config.K_nominal[0], 0.0, 0.0)    # output units per degC
    if warming_C_per_h:
        config = with_overrides(config, warming_C_per_h=warming_C_per_h, bias_thermal_slope_per_C=slopes)
    sim = simulate(config, rng)
    result = calibrate_dynamic(sim.run, DynamicOptions(step_hz=step_hz))
    truth = sim.truth.flat()
    if warming_C_per_h:
        truth.update(zip(THERMAL_NAMES, slopes))
    live = result.extra["live"]
    rows = {}
    for p in PARAMETERS + (THERMAL_NAMES if warming_C_per_h else ()):
        value, sigma = result.flat()[p], result.flat_sigma()[p]
        live_value = live["values"][p]
        rows[p] = (np.nan if value is None else value - truth[p], np.nan if sigma is None else sigma,
                   np.nan if live_value is None else live_value - truth[p], live["sigma"][p] or np.nan)
    return name, rows


def render_thermal(name, runs, K_nominal) -> str:
    """k_T's errors against its sigmas (mg/degC; null where a run did not show it)."""
    lines = [f"### {name}: k_T, {len(runs)} seeds", "",
             "| parameter | unit | RMS error | mean sigma | RMS(err/sigma) | runs that showed it |",
             "|---|---|---|---|---|---|"]
    for p in THERMAL_NAMES:
        scale = 1e3 / K_nominal["xyz".index(p[-1])]
        e = np.array([r[p][0] for r in runs]) * scale
        s = np.array([r[p][1] for r in runs]) * scale
        shown = ~np.isnan(e)
        lines.append(f"| {p} | mg/degC | {np.sqrt(np.mean(e[shown] ** 2)):.4g} | {np.mean(s[shown]):.4g} | "
                     f"{np.sqrt(np.mean((e[shown] / s[shown]) ** 2)):.2f} | {int(shown.sum())} |")
    return "\n".join(lines + [""])


def one_timing_run(job):
    """(estimated, not estimated) errors and sigmas of one run with drawn timing errors."""
    seed, step_hz = job
    rng = np.random.default_rng(seed)
    offset_ms, drift_ppm = rng.uniform(0.0, 20.0), rng.uniform(-200.0, 200.0)
    sim = simulate(with_overrides(preset("table4-exp1", rng), angle_offset_ms=offset_ms, clock_drift_ppm=drift_ppm),
                   rng)
    truth = sim.truth.flat()
    rows = {}
    for estimate in (True, False):
        result = calibrate_dynamic(sim.run, DynamicOptions(step_hz=step_hz, estimate_timing=estimate))
        for p in PARAMETERS + (TIMING_NAMES if estimate else ()):
            rows.setdefault(p, []).extend([result.flat()[p] - truth[p], result.flat_sigma()[p]])
    return rows


def render_timing(runs, bound, K_nominal, step_hz) -> str:
    lines = [f"### table4-exp1 with offset U(0, 20) ms and drift U(-200, 200) ppm: {len(runs)} seeds, 1 kHz, 15 mg, "
             f"filter steps at {step_hz:g} Hz", "",
             "| parameter | unit | CRLB | RMS/CRLB estimated | RMS(err/sigma) estimated | RMS/CRLB not estimated "
             "| RMS(err/sigma) not estimated |", "|---|---|---|---|---|---|---|"]
    ratios, ratios_without = [], []
    for p in PARAMETERS + TIMING_NAMES:
        scale, unit = deviation_scale(p, K_nominal)
        cells = np.array([r[p] for r in runs]) * scale
        crlb = bound.sigma[p] * scale
        ratio = np.sqrt(np.mean(cells[:, 0] ** 2)) / crlb
        norm = np.sqrt(np.mean((cells[:, 0] / cells[:, 1]) ** 2))
        ratios.append(ratio)
        row = f"| {p} | {unit} | {crlb:.4g} | {ratio:.2f} | {norm:.2f} |"
        if cells.shape[1] == 4:
            ratios_without.append(np.sqrt(np.mean(cells[:, 2] ** 2)) / crlb)
            row += f" {ratios_without[-1]:.2f} | {np.sqrt(np.mean((cells[:, 2] / cells[:, 3]) ** 2)):.2f} |"
        else:
            row += " - | - |"
        lines.append(row)
    lines += ["", f"pooled RMS/CRLB: estimated {np.sqrt(np.mean(np.square(ratios))):.3f} (all 20), "
                  f"{np.sqrt(np.mean(np.square(ratios[:len(PARAMETERS)]))):.3f} (the 18); "
                  f"not estimated {np.sqrt(np.mean(np.square(ratios_without))):.3f} (the 18)", ""]
    return "\n".join(lines)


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
    parser.add_argument("--timing", action="store_true", help="runs with drawn offset and drift (issue 11)")
    parser.add_argument("--warming-C-per-h", type=float, default=0.0,
                        help="the module warms at this rate; the filter estimates k_T (default 0: no temperature)")
    parser.add_argument("--thermal-slope-mg-per-C", type=float, default=0.5,
                        help="with --warming-C-per-h: x's zero offset moves this much per degC (default 0.5)")
    parser.add_argument("--trajectory", type=Path,
                        help="every run follows this trajectory file instead of the preset's")
    args = parser.parse_args(argv)

    start = time.perf_counter()
    if args.timing:
        with Pool(args.workers) as pool:
            runs = pool.map(one_timing_run, [(args.first_seed + k, args.step_hz) for k in range(args.seeds)])
        config = preset("table4-exp1", np.random.default_rng(0))
        bound = cramer_rao(config, level_sigma_arcmin=config.imperfections.level_sigma_arcsec / 60.0)
        text = render_timing(runs, bound, config.K_nominal, args.step_hz)
        print(text)
        print(f"({len(runs)} runs, each twice, in {time.perf_counter() - start:.0f} s on {args.workers} workers)")
        if args.markdown:
            write_text(args.markdown, text + "\n")
        return 0
    # Independent noise for each preset: seeds first_seed + 10000 * preset index + k.
    jobs = [(name, args.first_seed + 10000 * i + k, args.step_hz, args.warming_C_per_h, args.thermal_slope_mg_per_C,
             args.trajectory) for i, name in enumerate(args.presets) for k in range(args.seeds)]
    with Pool(args.workers) as pool:
        results = pool.map(one_run, jobs)
    out = []
    for name in args.presets:
        config = preset_on(name, np.random.default_rng(0), args.trajectory)
        bound = cramer_rao(config, level_sigma_arcmin=config.imperfections.level_sigma_arcsec / 60.0)
        runs = [rows for n, rows in results if n == name]
        out.append(render(name, summarise(name, runs, bound, config.K_nominal), len(runs), args.step_hz))
        if args.warming_C_per_h:
            out.append(render_thermal(name, runs, config.K_nominal))
    text = "\n".join(out)
    print(text)
    print(f"({len(jobs)} runs in {time.perf_counter() - start:.0f} s on {args.workers} workers)")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        write_text(args.markdown, text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
