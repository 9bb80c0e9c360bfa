"""The shortest plan: the search across the families, then verified by simulation.

First the search (estimator.plan_optimise.optimise_families with `triadcal plan --optimise`'s
defaults: table4-exp1 truth, 1 kHz, 15 mg, level reading 0.5', 75.4 deg/s, 25.1 deg/s^2) for
Table 2 without dK at 3 sigma: each family's shortest test beside its bound (the rate limit
doubled), the winner checked against the target (a test of at most 33 s within the stand's
limits, the search under 20 s). Then, for the optimised trajectory
(resources/trajectories/shortest-table2-3sigma-segments.json), the
seed's law (10 s still + 90 s of seed eq. 9) and the seed's law cut to the optimised
test's duration, simulates >= 20 runs each (table4-exp1 truth, 1 kHz, 15 mg, level
reading 0.5') and estimates every run twice:

- with the dynamic method (estimator.dynamic.calibrate_dynamic: the product's filter,
  from the recorded readings only);
- with the maximum-likelihood reference (estimator.crlb.maximum_likelihood: Gauss-Newton
  on the output-error model along the commanded motion), the efficient estimator the
  bound speaks of.

Per parameter it prints the predicted bound, the RMS errors achieved and their ratio to
the bound, in mg, %, arcmin and mm, with the requirement (limit / 3) and the durations.

    .venv/bin/python benchmarks/shortest_plan.py [--search-only] [--seeds 20] [--trajectory PATH]
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from triadcal.estimator.crlb import (
    CramerRaoBound,
    bound_from_fisher,
    cramer_rao,
    maximum_likelihood,
    parameter_names,
    parameters_of,  # noqa: E402
)
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.plan_optimise import optimise_families, parse_requirements, winner
from triadcal.estimator.simulate import preset, simulate  # noqa: E402
from triadcal.estimator.trajectory import HarmonicLaw  # noqa: E402
from triadcal.estimator.trajectory_file import load_trajectory  # noqa: E402

TRAJECTORY = Path(__file__).resolve().parents[1] / "resources" / "trajectories" / "shortest-table2-3sigma-segments.json"
TARGET_TEST_S, TARGET_SEARCH_S = 33.0, 20.0
LIMITS = StandLimits(75.4 * DEG, 25.1 * DEG)  # `triadcal plan`'s defaults
REQUIREMENT = "W0=0.6mg,angles=4arcmin,dR=3.5mm"  # seed Table 2 without dK (METHOD.md section 7)
CONFIDENCE = 3.0
NAMES = parameter_names(include_timing=False)  # the table's: the ML reference knows the clocks


def verify(label, trajectory, seeds, preset_name, dynamic):
    """RMS of error / bound per parameter for the dynamic method and the ML reference."""
    config = replace(preset(preset_name, np.random.default_rng(0)), trajectory=trajectory)
    level_sigma = config.imperfections.level_sigma_arcsec / 60
    start = time.perf_counter()
    bound = cramer_rao(config, level_sigma_arcmin=level_sigma)  # the plan's and the filter's: clocks estimated
    bound_s = time.perf_counter() - start
    known = cramer_rao(config, level_sigma_arcmin=level_sigma, include_timing=False)  # the ML reference's
    sigma_si, _ = bound_from_fisher(known.fisher, known.names)
    dyn, ml, dyn_s = [], [], 0.0
    for seed in range(seeds):
        sim = simulate(config, np.random.default_rng(1000 + seed))
        truth = sim.truth.flat()
        level = sim.run.meta.level_check.delta_psi_minus_delta_lambda2_arcmin
        theta = maximum_likelihood(config, sim.run.outputs, level, level_sigma_arcmin=level_sigma)
        ml.append((theta - parameters_of(config)) / np.array([sigma_si[n] for n in NAMES]))
        if dynamic is not None:
            start = time.perf_counter()
            got = dynamic(sim.run).flat()
            dyn_s += time.perf_counter() - start
            dyn.append([np.nan if got.get(n) is None else (got[n] - truth[n]) / bound.sigma[n] for n in NAMES])
    rms = lambda e: np.sqrt(np.nanmean(np.square(e), axis=0)) if len(e) else None  # noqa: E731
    print(f"{label}: {trajectory.duration_s:.1f} s test ({trajectory.still_s:.1f} s still + "
          f"{trajectory.duration_s - trajectory.still_s:.1f} s motion), {seeds} seeds; "
          f"bound of {bound.samples} samples in "
          f"{bound_s:.2f} s" + (f"; dynamic estimator {dyn_s / seeds:.2f} s per run" if dynamic else ""))
    return bound, rms(dyn), rms(ml)


def search(preset_name: str) -> bool:
    """The search as `triadcal plan --optimise` runs it; True when the winner meets the target."""
    config = preset(preset_name, np.random.default_rng(0))
    start, cpu = time.perf_counter(), time.process_time()
    results = optimise_families(config, parse_requirements(REQUIREMENT), CONFIDENCE, LIMITS)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    best = winner(results)
    print(f"search for {REQUIREMENT} at k = {CONFIDENCE:g}: {wall:.1f} s ({cpu:.1f} s of CPU)")
    print(f"{'family':<16}{'test':>9}{'bound':>9}{'above it':>10}   binding")
    for r in results:
        test = f"{r.best.law.duration_s:.1f} s" if r.best.met else "not met"
        bound = "-" if r.relaxed_s is None else f"{r.relaxed_s:.1f} s"
        above = f"{r.best.law.duration_s / r.relaxed_s - 1:+.0%}" if r.best.met and r.relaxed_s else "-"
        print(f"{r.family:<16}{test:>9}{bound:>9}{above:>10}   {r.best.binding} {r.best.ratios[r.best.binding]:.2f}")
    problems = LIMITS.violations(best.best.law)
    ok = best.best.met and best.best.law.duration_s <= TARGET_TEST_S and not problems and cpu <= TARGET_SEARCH_S
    print(f"winner: {best.family}, {best.best.law.duration_s:.1f} s test (target <= {TARGET_TEST_S:g} s), "
          f"limits {'kept' if not problems else 'broken: ' + '; '.join(problems)}, search {cpu:.1f} s of CPU "
          f"(target < {TARGET_SEARCH_S:g} s): target " + ("met" if ok else "NOT met"))
    return ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--trajectory", type=Path, default=TRAJECTORY)
    parser.add_argument("--preset", default="table4-exp1")
    parser.add_argument("--search-only", action="store_true", help="the search and its target, no simulation")
    args = parser.parse_args(argv)
    met = search(args.preset)
    if args.search_only:
        return 0 if met else 1
    try:
        from triadcal.estimator.dynamic import calibrate_dynamic
    except ImportError as exc:
        print(f"dynamic estimator pending (not importable: {exc}); the ML reference alone follows")
        calibrate_dynamic = None
    requirements = {n: r for r in parse_requirements(REQUIREMENT) for n in r.names}
    optimised = load_trajectory(args.trajectory)
    cut = HarmonicLaw(oscillation_s=optimised.duration_s - HarmonicLaw().still_s)  # the seed's law, same time
    plans = [("optimised", optimised), ("seed's law", HarmonicLaw()), ("seed, same time", cut)]
    results = [verify(label, law, args.seeds, args.preset, calibrate_dynamic) for label, law in plans]

    print("\nper plan: bound (1 sigma, the clocks estimated as the dynamic method does), RMS error of the "
          "dynamic method, RMS/bound of the dynamic method and of the ML reference (against the bound "
          "with the clocks known)")
    head = f"{'parameter':<14}{'unit':<7}{'limit/3':>8}"
    for label, _ in plans:
        head += f" | {label:>15}{'dyn RMS':>8}{'/bound':>7}{'ML':>6}"
    print(head)
    for i, name in enumerate(NAMES):
        req = requirements.get(name)
        line = f"{name:<14}{CramerRaoBound.deviation_unit(name):<7}"
        line += f"{req.limit / CONFIDENCE:>8.4g}" if req else f"{'':>8}"
        for bound, dyn, ml in results:
            b = bound.deviation_sigma(name)
            d = None if dyn is None or np.isnan(dyn[i]) else dyn[i]
            line += f" | {b:>15.3g}{_fmt(None if d is None else d * b):>8}{_fmt(d):>7}{ml[i]:>6.2f}"
        print(line)
    # With N seeds an RMS is estimated to 1/sqrt(2N) (1 sigma): "meets its predicted accuracy"
    # means RMS/bound within 3 of those of 1 per parameter, and pooled over all of them.
    per_parameter = 1 + 3 / np.sqrt(2 * args.seeds)
    print(f"\nRMS/bound consistent with 1 at {args.seeds} seeds: per parameter <= {per_parameter:.2f}")
    for (label, law), (bound, dyn, ml) in zip(plans, results):
        pooled_limit = 1 + 3 / np.sqrt(2 * args.seeds * len(NAMES))
        for who, ratios in (("dynamic", dyn), ("ML", ml)):
            if ratios is None:
                continue
            pooled = float(np.sqrt(np.nanmean(np.square(ratios))))
            ok = np.nanmax(ratios) <= per_parameter and pooled <= pooled_limit
            worst = max((CONFIDENCE * ratios[i] * bound.deviation_sigma(n) / requirements[n].limit, n)
                        for i, n in enumerate(NAMES) if n in requirements)
            print(f"{label:>16}, {who:>7}: {law.duration_s:5.1f} s test; RMS/bound pooled {pooled:.2f} "
                  f"(<= {pooled_limit:.2f}), worst {np.nanmax(ratios):.2f}: predicted accuracy "
                  + ("met" if ok else "NOT met")
                  + f"; {CONFIDENCE:g} x achieved RMS / Table 2 limit, worst {worst[0]:.2f} ({worst[1]})")
    return 0


def _fmt(v):
    return "-" if v is None else f"{v:.3g}"


if __name__ == "__main__":
    sys.exit(main())
