"""The shortest plan, verified by simulation: bound versus what the dynamic estimator achieves.

For the optimised profile (resources/profiles/motion/shortest-table2-3sigma.json), the seed's
law (10 s still + 90 s of seed eq. 9) and the seed's law cut to the optimised test's
duration, simulates >= 20 runs each (table4-exp1 truth,
1 kHz, 15 mg, level reading 0.5'), calibrates them with estimator.dynamic, and prints
per parameter the predicted bound, the RMS error achieved, RMS/bound and the
requirement, with the test durations side by side.

    .venv/bin/python benchmarks/shortest_plan.py [--seeds 20] [--profile PATH]
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from estimator.crlb import CramerRaoBound, cramer_rao  # noqa: E402
from estimator.plan_optimise import load_motion_profile, parse_requirements  # noqa: E402
from estimator.simulate import preset, simulate  # noqa: E402
from estimator.trajectory import HarmonicLaw  # noqa: E402

PROFILE = Path(__file__).resolve().parents[1] / "resources" / "profiles" / "motion" / "shortest-table2-3sigma.json"
REQUIREMENT = "W0=0.6mg,angles=4arcmin,dR=3.5mm"  # seed Table 2 without dK (METHOD.md section 7)
CONFIDENCE = 3.0


def deviations(flat: dict, K_nominal, W0_nominal) -> dict:
    """Values in the units of the requirements: W0 in mg and K in % of nominal, others as reported."""
    out = {}
    for name, v in flat.items():
        if v is None:
            out[name] = None
        elif name.startswith("W0_"):
            i = "xyz".index(name[-1])
            out[name] = (v - W0_nominal[i]) / K_nominal[i] * 1e3
        elif name in ("K_x", "K_y", "K_z"):
            i = "xyz".index(name[-1])
            out[name] = (v / K_nominal[i] - 1) * 100
        else:
            out[name] = v
    return out


def verify(label, trajectory, seeds, preset_name):
    from estimator.dynamic import calibrate_dynamic

    config = replace(preset(preset_name, np.random.default_rng(0)), trajectory=trajectory)
    start = time.perf_counter()
    bound = cramer_rao(config, level_sigma_arcmin=config.imperfections.level_sigma_arcsec / 60)
    bound_s = time.perf_counter() - start
    errors, normalised, wall = {n: [] for n in bound.names}, {n: [] for n in bound.names}, 0.0
    for seed in range(seeds):
        sim = simulate(config, np.random.default_rng(1000 + seed))
        start = time.perf_counter()
        result = calibrate_dynamic(sim.run)
        wall += time.perf_counter() - start
        truth = deviations(sim.truth.flat(), config.K_nominal, config.W0_nominal)
        got = deviations(result.flat(), config.K_nominal, config.W0_nominal)
        sig = result.flat_sigma()
        for name in bound.names:
            if got.get(name) is not None:
                errors[name].append(got[name] - truth[name])
                if sig.get(name):
                    normalised[name].append((result.flat()[name] - sim.truth.flat()[name]) / sig[name])
    rms = {n: float(np.sqrt(np.mean(np.square(e)))) if e else None for n, e in errors.items()}
    nrms = {n: float(np.sqrt(np.mean(np.square(e)))) if e else None for n, e in normalised.items()}
    print(f"{label}: {trajectory.duration_s:.1f} s test ({trajectory.still_s:.1f} s still + "
          f"{trajectory.oscillation_s:.1f} s oscillation), {seeds} seeds, estimator {wall / seeds:.2f} s per run, "
          f"bound of {bound.samples} samples in {bound_s:.2f} s")
    return bound, rms, nrms


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--profile", type=Path, default=PROFILE)
    parser.add_argument("--preset", default="table4-exp1")
    args = parser.parse_args(argv)
    try:
        import estimator.dynamic  # noqa: F401
    except ImportError as exc:
        print(f"pending: the dynamic estimator is not importable ({exc})")
        return 1
    requirements = {n: r for r in parse_requirements(REQUIREMENT) for n in r.names}
    optimised = load_motion_profile(args.profile)
    cut = HarmonicLaw(oscillation_s=optimised.duration_s - HarmonicLaw().still_s)
    plans = [("optimised", optimised), ("seed's law", HarmonicLaw()), ("seed cut to same time", cut)]
    results = [verify(label, law, args.seeds, args.preset) for label, law in plans]

    head = f"{'parameter':<14}{'unit':<7}{'limit/3':>8}"
    for label, _ in plans:
        head += f" | {label + ': bound':>18}{'RMS':>8}{'RMS/bd':>7}{'nRMS':>6}"
    print(head)
    met = {label: True for label, _ in plans}
    for name in results[0][0].names:
        unit = CramerRaoBound.deviation_unit(name)
        req = requirements.get(name)
        line = f"{name:<14}{unit:<7}{(req.limit / CONFIDENCE if req else float('nan')):>8.4g}"
        for (label, _), (bound, rms, nrms) in zip(plans, results):
            b, r, nr = bound.deviation_sigma(name), rms[name], nrms[name]
            line += f" | {_fmt(b):>18}{_fmt(r):>8}{_fmt(r / b if b and r is not None else None):>7}{_fmt(nr):>6}"
            if req and (r is None or CONFIDENCE * r > req.limit):
                met[label] = False
        print(line)
    for (label, law), _ in zip(plans, results):
        print(f"{label}: {law.duration_s:.1f} s; Table 2 without dK at {CONFIDENCE:g} x achieved RMS: "
              + ("met" if met[label] else "NOT met"))
    return 0


def _fmt(v):
    return "-" if v is None else f"{v:.3g}"


if __name__ == "__main__":
    sys.exit(main())
