"""`triadcal plan`: the Cramér–Rao bound of a planned test, and the shortest test for a requirement.

Without --optimise it prints the bound of every parameter for a trajectory (a trajectory
file, the seed's law with any of its parameters changed, or a static plan), which
parameters the plan cannot observe and, with --target, how long to oscillate. With
--optimise it searches the harmonic laws within the stand's limits for the shortest
test that meets --require at --coverage-k (U = k x bound) and writes it as a trajectory file (--out).
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import DURATION_S, DWELL_S, RATE_HZ, SEED, TIME_S, Number
from triadcal.app.commands.terminal_progress import TerminalProgress
from triadcal.app.commands.verdict_options import add_coverage_option, coverage_k
from triadcal.app.session.formats import TRAJECTORY, read_as
from triadcal.estimator.atomic import Named, check_outputs
from triadcal.estimator.crlb import CramerRaoBound, cramer_rao
from triadcal.estimator.model import DEG
from triadcal.estimator.motion_laws import MultiHarmonicLaw, SegmentLaw
from triadcal.estimator.multi.session import MAX_MODULES
from triadcal.estimator.plan_optimise import (
    RELAXED_RATE,
    FamilyResult,
    PlanError,
    PlanResult,
    Requirement,
    optimise_families,
    parse_requirements,
    requirement_ratios,
    seed_law_plan,
    time_to_meet,
    winner,
)
from triadcal.estimator.results import unit_of
from triadcal.estimator.simulate import PRESETS, SimulationConfig, preset, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan, Trajectory, peak_rate_and_acceleration
from triadcal.estimator.trajectory_file import save_trajectory
from triadcal.plugins.api import StandLimits
from triadcal.resources import resource_dir

SEED_LAW = HarmonicLaw()
# Built-in trajectories: `--trajectory NAME` looks here.
TRAJECTORY_DIR = resource_dir("trajectories")
# Default limits: what the seed's own law asks of its stand (75.4 deg/s, 25.0 deg/s^2),
# so that an optimised plan runs wherever the seed's law runs.
DEFAULT_PEAK_RATE_DEG_S = 75.4
DEFAULT_PEAK_ACC_DEG_S2 = 25.1


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Print the Cramér–Rao bound of every parameter for a planned test, the "
                     "parameters it cannot observe and, with --target, how long to oscillate. "
                     "With --optimise, find the shortest test (harmonic, multi-harmonic or segment laws) "
                     "that meets --require "
                     "within the stand's limits and write it as a trajectory file (--out).")
    m = p.add_argument_group("the motion (default: the seed's law, eq. 9)")
    built_in = ", ".join(sorted(p.stem for p in TRAJECTORY_DIR.glob("*.json")))
    m.add_argument("--trajectory", help="a trajectory JSON (format triadcal-motion-profile/1) or the name of a "
                                        f"built-in one (resources/trajectories: {built_in})")
    m.add_argument("--A1-deg", type=float, dest="A1_deg")
    m.add_argument("--T1-s", type=DURATION_S, dest="T1_s")
    m.add_argument("--A2-deg", type=float, dest="A2_deg")
    m.add_argument("--T2-s", type=DURATION_S, dest="T2_s")
    m.add_argument("--still-s", type=TIME_S)
    m.add_argument("--oscillation-s", type=DURATION_S)
    m.add_argument("--ramp-s", type=TIME_S, help="smooth-start time of the oscillation")
    m.add_argument("--positions", type=int, choices=(6, 12, 24), help="a static plan instead")
    m.add_argument("--dwell-s", type=DWELL_S, default=60.0, help="dwell per static position (default 60)")
    s = p.add_argument_group("the module and the extra step")
    s.add_argument("--preset", default="table4-exp1", choices=sorted(PRESETS),
                   help="the scenario whose truth, lever arm and nominal values linearise the model")
    s.add_argument("--rate-hz", type=RATE_HZ, default=1000.0, help="sample rate (default 1000)")
    s.add_argument("--noise-mg", type=float, default=15.0, help="white noise per output sample (default 15 mg)")
    s.add_argument("--level-sigma-arcmin", type=float, default=0.5, help="level reading's sigma (default 0.5)")
    s.add_argument("--no-level-check", action="store_true", help="without the extra step's level reading")
    s.add_argument("--nonlinearity", action="store_true", help="include the K_ij terms")
    s.add_argument("--modules", type=Number(1, MAX_MODULES, integer=True), metavar="N",
                   help="N modules on the platter (each its own errors and position): how the stand's "
                        "errors' bounds shrink as modules are added, and each module's bound with all N")
    s.add_argument("--fixture", type=Path, metavar="FIXTURE.json",
                   help="the same for the modules of a fixture file (serials and positions on the platter)")
    r = p.add_argument_group("requirements")
    r.add_argument("--target", help='accuracy to reach, e.g. "W0=0.6mg,K=0.012%%,angles=4arcmin,dR=3.5mm"')
    add_coverage_option(r, "--confidence")
    r.add_argument("--max-oscillation-s", type=DURATION_S,
                   help="longest oscillation (with --optimise: motion) to consider (default 90; 45 with --optimise)")
    o = p.add_argument_group("the shortest test for a required accuracy (--optimise)")
    o.add_argument("--optimise", action="store_true",
                   help="search the harmonic laws within the stand's limits for the shortest test that meets "
                        "--require (a progress bar on a terminal)")
    o.add_argument("--require", help="the accuracy to meet, in the syntax of --target")
    o.add_argument("--peak-rate-deg-s", type=float, default=DEFAULT_PEAK_RATE_DEG_S,
                   help=f"the stand's peak rate (default {DEFAULT_PEAK_RATE_DEG_S:g}, what the seed's law needs)")
    o.add_argument("--peak-acc-deg-s2", type=float, default=DEFAULT_PEAK_ACC_DEG_S2,
                   help=f"the stand's peak acceleration (default {DEFAULT_PEAK_ACC_DEG_S2:g})")
    o.add_argument("--lambda1-range-deg", type=float, nargs=2, metavar=("MIN", "MAX"),
                   help="the outer axis' travel in deg, when it cannot turn freely (it must contain 0)")
    o.add_argument("--lambda2-range-deg", type=float, nargs=2, metavar=("MIN", "MAX"),
                   help="the inner axis' travel in deg, when it cannot turn freely (it must contain 0)")
    o.add_argument("--gyro-range-deg-s", type=float,
                   help="measuring range of gyros in the module: one more limit on the rates")
    o.add_argument("--iterations", type=int, default=10, help="generations of each family's search (default 10)")
    o.add_argument("--population", type=int, default=5, help="candidates per generation and variable (default 5)")
    o.add_argument("--seed", type=SEED, default=0, help="random seed of the search (default 0)")
    o.add_argument("--out", type=Path, help="write the plan as a trajectory JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    coverage_k(args)
    if args.max_oscillation_s is None:  # the search needs less: its targets are well under 45 s
        args.max_oscillation_s = 45.0 if args.optimise else 90.0
    if args.out is not None:
        check_outputs([("--out", args.out)], _inputs(args))
    if args.noise_mg <= 0:  # --rate-hz and --max-oscillation-s are positive by their option types
        raise CliError("--noise-mg must be positive")
    level = None if args.no_level_check else args.level_sigma_arcmin
    if level is not None and level <= 0:
        raise CliError("--level-sigma-arcmin must be positive (or use --no-level-check)")
    config = with_overrides(preset(args.preset, np.random.default_rng(0)), sample_rate_hz=args.rate_hz,
                            noise_mg=args.noise_mg, with_level_check=level is not None)
    conditions = (f"{args.rate_hz:g} Hz, noise {args.noise_mg:g} mg, "
                  + ("no level reading" if level is None else f"level reading sigma {level:g} arcmin"))
    if args.optimise:
        return _optimise(args, config, level, conditions)

    requirements = _requirements("--target", args.target) if args.target else None  # refused before any output
    trajectory = _trajectory(args)
    if args.target and not isinstance(trajectory, HarmonicLaw):
        raise CliError("--target asks how long to oscillate; it applies to a harmonic law, not a static plan")
    config = replace(config, trajectory=trajectory)
    if args.modules is not None or args.fixture is not None:
        if args.target:
            raise CliError("--target applies to one module; with --modules the plan prints the session's bounds")
        return _session(args, config, trajectory, level, conditions)
    start = time.perf_counter()
    bound = cramer_rao(config, level_sigma_arcmin=level, include_nonlinearity=args.nonlinearity)
    print(_describe(trajectory))
    print(f"at {conditions}: {bound.samples} samples, {bound.duration_s:.1f} s "
          f"(bound computed in {time.perf_counter() - start:.2f} s)")
    _print_bound(bound)
    if requirements is not None:
        assert isinstance(trajectory, HarmonicLaw)  # --target was refused above for a static plan
        oscillation_s, reached = time_to_meet(config, requirements, args.coverage_k,
                                              max_oscillation_s=args.max_oscillation_s, level_sigma_arcmin=level,
                                              include_nonlinearity=args.nonlinearity)
        _print_time_to_meet(args.target, args.coverage_k, oscillation_s, reached, requirements,
                            args.max_oscillation_s, trajectory.still_s)
    return 0


def _inputs(args: argparse.Namespace) -> list[Named]:
    trajectory = trajectory_path(args.trajectory) if args.trajectory else None
    return [(flag, path) for flag, path in (("--trajectory", trajectory), ("--fixture", args.fixture)) if path]


def _requirements(flag: str, text: str) -> list[Requirement]:
    try:
        return parse_requirements(text)
    except PlanError as exc:
        raise CliError(f"{flag}: {exc}") from None


def _session(args: argparse.Namespace, config: SimulationConfig, trajectory: HarmonicLaw | StaticPlan,
             level: float | None, conditions: str) -> int:
    """The stand's bounds with 1..N modules on the platter, then module 1's bound with all N."""
    from triadcal.app.commands.simulate import session_fixture
    from triadcal.estimator.crlb import STAND_NAMES
    from triadcal.estimator.multi.bound import bounds_as_added
    from triadcal.estimator.multi.simulate import module_configs

    fixture = session_fixture(args, config)
    configs = list(module_configs(config, fixture, np.random.default_rng(0)).values())
    start = time.perf_counter()
    added = bounds_as_added(configs, level_sigma_arcmin=level, include_nonlinearity=args.nonlinearity)
    stand = [bounds[0].sigma for bounds in added]
    print(_describe(trajectory))
    print(f"at {conditions}, {fixture.name or 'the fixture'} (bounds computed in "
          f"{time.perf_counter() - start:.2f} s); the stand's errors as modules are added, 1 sigma in arcmin:")
    print(f"{'modules':<9}" + "".join(f"{n:>15}" for n in STAND_NAMES) + "   x sqrt(N) / one module's")
    for n, row in enumerate(stand, start=1):
        cells = "".join(f"{row[k]:>15.3g}" if row[k] is not None else f"{'-':>15}" for k in STAND_NAMES)
        shrink = " ".join(f"{row[k] * np.sqrt(n) / stand[0][k]:.2f}" if row[k] and stand[0][k] else "-"
                          for k in STAND_NAMES)
        print(f"{n:<9}{cells}   {shrink}")
    print("(1.00 in the last columns: 1/sqrt(N); delta_lambda2 shrinks less, since only the level reading "
          "separates it from every module's gamma_y and gamma_z)")
    print(f"module {fixture.serials[0]}, 1 of {len(fixture)}, in the joint estimate:")
    _print_bound(added[-1][0])
    return 0


def _trajectory(args: argparse.Namespace) -> HarmonicLaw | StaticPlan:
    law_options = {"A1_deg": args.A1_deg, "T1_s": args.T1_s, "A2_deg": args.A2_deg, "T2_s": args.T2_s,
                   "still_s": args.still_s, "oscillation_s": args.oscillation_s, "ramp_s": args.ramp_s}
    given = {k: v for k, v in law_options.items() if v is not None}
    if args.positions and (given or args.trajectory):
        raise CliError("--positions is a static plan; it cannot be combined with --trajectory or harmonic-law options")
    if args.positions:
        return StaticPlan.standard(args.positions, dwell_s=args.dwell_s)
    base = read_as(trajectory_path(args.trajectory), TRAJECTORY, "--trajectory") if args.trajectory else SEED_LAW
    if not given:
        return base
    if not isinstance(base, HarmonicLaw):
        raise CliError(f"{args.trajectory}: a static plan has no harmonic-law parameters to change")
    if any(v < 0 for v in given.values()) or any(given.get(k) == 0 for k in ("T1_s", "T2_s")):
        raise CliError("harmonic-law options must not be negative, and periods must be positive")
    for key in ("A1_deg", "A2_deg"):
        if key in given:
            given[key.replace("_deg", "_rad")] = given.pop(key) * DEG
    return replace(base, **given)


def trajectory_path(name_or_path: str) -> Path:
    """A path as given, or a built-in trajectory by name."""
    path = Path(name_or_path)
    if path.suffix == ".json" or path.exists():
        return path
    return TRAJECTORY_DIR / f"{name_or_path}.json"


def _describe(trajectory: Trajectory) -> str:
    rate, acc = peak_rate_and_acceleration(trajectory)
    peaks = f"peak rate {np.degrees(rate):.1f} deg/s, peak acceleration {np.degrees(acc):.1f} deg/s^2"
    if isinstance(trajectory, HarmonicLaw):
        return (f"harmonic law: A1 {np.degrees(trajectory.A1_rad):.1f} deg, T1 {trajectory.T1_s:.2f} s, "
                f"A2 {np.degrees(trajectory.A2_rad):.1f} deg, T2 {trajectory.T2_s:.2f} s; "
                f"still {trajectory.still_s:.1f} s, "
                f"oscillation {trajectory.oscillation_s:.1f} s (smooth start over {trajectory.ramp_s:.1f} s); {peaks}")
    if isinstance(trajectory, MultiHarmonicLaw):
        terms = "; ".join(f"lambda{i} " + " + ".join(f"{np.degrees(a):.1f} deg/{T:.2f} s" for a, T, _ in axis)
                          for i, axis in ((1, trajectory.harmonics1), (2, trajectory.harmonics2)))
        return (f"multi-harmonic law: {terms}; still {trajectory.still_s:.1f} s, motion {trajectory.motion_s:.1f} s "
                f"(smooth start over {trajectory.ramp_s:.1f} s); {peaks}")
    if isinstance(trajectory, SegmentLaw):
        rates = "; ".join(f"lambda{i} " + ", ".join(f"{np.degrees(r):.1f} deg/s x {h:.2f} s" for r, h in axis[:3])
                          + " ..." for i, axis in ((1, trajectory.segments1), (2, trajectory.segments2)))
        return (f"segment law: {rates}; turns at {np.degrees(trajectory.acc_rad_s2):.1f} deg/s^2; "
                f"still {trajectory.still_s:.1f} s, motion {trajectory.motion_s:.1f} s; {peaks}")
    assert isinstance(trajectory, StaticPlan)
    return f"static plan: {len(trajectory.positions_rad)} positions, dwell {trajectory.dwell_s:g} s; {peaks}"


def _print_bound(bound: CramerRaoBound) -> None:
    print(f"{'parameter':<15}{'1-sigma bound':>22}{'deviation':>16}")
    for name in bound.names:
        s = bound.sigma[name]
        if s is None:
            print(f"{name:<15}{'not observable':>22}")
            continue
        unit = CramerRaoBound.deviation_unit(name)
        line = f"{name:<15}{s:>15.4g} {unit_of(name):<6}"
        if unit != unit_of(name):
            line += f"{bound.deviation_sigma(name):>10.4g} {unit}"
        print(line.rstrip())
    if bound.unobservable:
        print(f"not observable with this plan: {', '.join(bound.unobservable)}"
              + (" (not separable without the level reading z = dpsi - dlambda2)"
                 if "delta_lambda2" in bound.unobservable else ""))
    else:
        print("every parameter is observable")


def _print_time_to_meet(text: str, k: float, oscillation_s: float | None, reached: CramerRaoBound,
                        requirements: list[Requirement], max_s: float, still_s: float) -> None:
    ratios = requirement_ratios(reached, requirements, k)
    binding = max(ratios, key=ratios.__getitem__)
    if oscillation_s is None:
        worst = "not observable" if np.isinf(ratios[binding]) else f"at {ratios[binding]:.2f} x its limit"
        print(f"target {text} at k = {k:g}: not reached within {max_s:g} s of oscillation; "
              f"the worst is {binding}, {worst}")
    else:
        print(f"target {text} at k = {k:g}: oscillate {oscillation_s:.1f} s "
              f"(test {still_s + oscillation_s:.1f} s with the still time); binding: {binding}")


def _optimise(args: argparse.Namespace, config: SimulationConfig, level: float | None, conditions: str) -> int:
    if not args.require:
        raise CliError('--optimise needs --require, e.g. --require "W0=0.6mg,angles=4arcmin,dR=3.5mm"')
    requirements = _requirements("--require", args.require)
    rate_limit = args.peak_rate_deg_s
    if args.gyro_range_deg_s is not None:
        rate_limit = min(rate_limit, args.gyro_range_deg_s)
    if rate_limit <= 0 or args.peak_acc_deg_s2 <= 0:
        raise CliError("--peak-rate-deg-s, --peak-acc-deg-s2 and --gyro-range-deg-s must be positive")
    if args.iterations < 1 or args.population < 2:
        raise CliError("--iterations must be at least 1 and --population at least 2")
    spans = [None if r is None else (r[0] * DEG, r[1] * DEG) for r in (args.lambda1_range_deg, args.lambda2_range_deg)]
    for axis, span in enumerate(spans):
        if span is not None and not span[0] < 0 < span[1]:
            raise CliError(f"--lambda{axis + 1}-range-deg must contain 0 (the law swings about it)")
    limits = StandLimits(rate_limit * DEG, args.peak_acc_deg_s2 * DEG, *spans)
    start = time.perf_counter()
    with TerminalProgress("searching the shortest plan", "steps") as progress:
        results = optimise_families(config, requirements, args.coverage_k, limits,
                                    max_motion_s=args.max_oscillation_s, level_sigma_arcmin=level, seed=args.seed,
                                    max_iterations=args.iterations, population=args.population, progress=progress)
    best = winner(results).best
    problems = limits.violations(best.law)
    if problems:  # the search checks the same limits; this guards the written file
        raise CliError(f"the optimum breaks the stand's limits: {'; '.join(problems)}")
    seed = seed_law_plan(config, requirements, args.coverage_k, max_oscillation_s=args.max_oscillation_s,
                         level_sigma_arcmin=level)

    print(f"requirement {args.require} at k = {args.coverage_k:g}; {conditions}; limits: "
          f"{rate_limit:g} deg/s, {args.peak_acc_deg_s2:g} deg/s^2"
          + "".join(f", lambda{i + 1} {r[0]:g}..{r[1]:g} deg"
                    for i, r in enumerate((args.lambda1_range_deg, args.lambda2_range_deg)) if r)
          + f" (search {time.perf_counter() - start:.1f} s)")
    print("shortest plan: " + _describe(best.law))
    print("seed's law:    " + _describe(seed.law)
          + ("" if seed.met else f"  [does not meet the requirement in {max(args.max_oscillation_s, 90):g} s]"))
    _print_comparison(best, seed, requirements, args.coverage_k)
    _print_families(results, best)
    if best.met:
        print(f"binding requirement: {best.binding} ({best.ratios[best.binding]:.2f} of its limit)")
    else:
        print(f"no law within the limits meets the requirement in {args.max_oscillation_s:g} s of "
              f"oscillation; the best reaches {best.binding} at {best.ratios[best.binding]:.2f} x its limit")
    if best.bound.unobservable:
        print(f"not observable with this plan: {', '.join(best.bound.unobservable)}")
    if args.out:
        save_trajectory(args.out, best.law, **_trajectory_extra(best, args, rate_limit, level))
        print(f"wrote {args.out}")
    return 0


def _print_families(results: list[FamilyResult], best: PlanResult) -> None:
    print(f"rate limit x {RELAXED_RATE:g} for each family's bound")
    print(f"{'family':<16}{'test':>8}{'bound':>8}{'above it':>10}   binding")
    for r in results:
        test = f"{r.best.law.duration_s:.1f} s" if r.best.met else "not met"
        bound = "-" if r.relaxed_s is None else f"{r.relaxed_s:.1f} s"
        above = (f"{r.best.law.duration_s / r.relaxed_s - 1:+.0%}" if r.best.met and r.relaxed_s else "-")
        mark = "  <- shortest" if r.best is best else ""
        print(f"{r.family:<16}{test:>8}{bound:>8}{above:>10}   {r.best.binding} "
              f"{r.best.ratios[r.best.binding]:.2f}{mark}")


def _print_comparison(best: PlanResult, seed: PlanResult, requirements: list[Requirement], k: float) -> None:
    def cell(bound: CramerRaoBound, name: str) -> str:
        s = bound.deviation_sigma(name)
        return "unobservable" if s is None else f"{k * s:.4g}"

    print(f"{'parameter':<15}{'limit':>12}{'shortest plan':>16}{'seed law':>12}   (U = {k:g} x bound)")
    for req in requirements:
        for name in req.names:
            print(f"{name:<15}{req.limit:>9.4g} {req.unit:<3}{cell(best.bound, name):>15}{cell(seed.bound, name):>12}")
    print(f"{'test duration':<15}{'':>12}{best.law.duration_s:>14.1f} s{seed.law.duration_s:>10.1f} s")


def _trajectory_extra(best: PlanResult, args: argparse.Namespace, rate_limit: float,
                      level: float | None) -> dict[str, Any]:
    return {
        "name": "shortest plan for " + args.require,
        "design": {"requirement": args.require, "coverage_k": args.coverage_k, "met": bool(best.met),
                   "binding": best.binding, "sample_rate_hz": args.rate_hz, "noise_mg": args.noise_mg,
                   "level_sigma_arcmin": level, "preset": args.preset,
                   "limits": {"peak_rate_deg_s": rate_limit, "peak_acc_deg_s2": args.peak_acc_deg_s2,
                              "lambda1_range_deg": args.lambda1_range_deg,
                              "lambda2_range_deg": args.lambda2_range_deg},
                   "peak_rate_deg_s": round(float(np.degrees(best.peak_rate_rad_s)), 3),
                   "peak_acc_deg_s2": round(float(np.degrees(best.peak_acc_rad_s2)), 3)},
        "predicted_sigma": {n: best.bound.deviation_sigma(n) for n in best.bound.names},
        "predicted_units": {n: CramerRaoBound.deviation_unit(n) for n in best.bound.names},
    }
