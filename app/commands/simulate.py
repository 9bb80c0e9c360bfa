"""`triadcal simulate`: a recording with known truth from the virtual stand and triad."""
from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import DWELL_S, RATE_HZ, SEED, TIME_S, Number
from triadcal.app.commands.simulate_imu import GYRO_TRUTH, add_imu_options, imu_asked, imu_config, simulate_imu_run
from triadcal.app.session.formats import FIXTURE, load_result, read_as
from triadcal.estimator.atomic import Named, check_outputs
from triadcal.estimator.model import ARCMIN, StandErrors
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.session import MAX_MODULES
from triadcal.estimator.multi.simulate import evenly, write_simulated_session
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import run_outputs
from triadcal.estimator.simulate import (
    PRESETS,
    SimulationConfig,
    Truth,
    preset,
    random_triad,
    simulate_to_file,
    with_overrides,
)
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan
from triadcal.plugins.sim.devices import RIG_SETTINGS

RUN_FILES = ("run.csv", "run.json", "truth.json")
DEFAULT_DWELL_S = 60.0
# The virtual rig's settings take the ranges the sim device takes in the window.
RIG = {setting.name: Number.of(setting) for setting in RIG_SETTINGS}
# A module warming by 60 deg C in an hour is six times the seed's worst case (10 deg C/h); a bias
# moving by 10 % of the nominal sensitivity per deg C is far beyond any MEMS datasheet's.
WARMING_C_PER_H = Number(-60.0, 60.0, "degC/h")
THERMAL_SLOPE = Number(-20.0, 20.0, "output units/degC")


def register(p: argparse.ArgumentParser) -> None:
    p.description = ("Simulate a run on the virtual stand and write DIR/run.csv, DIR/run.json "
                     "(the run format) and DIR/truth.json (the result format with the true values).")
    p.add_argument("--preset", default="table4-exp1", choices=sorted(PRESETS))
    p.add_argument("--seed", type=SEED, default=0, help="random seed for noise and any random truth (default 0)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--modules", type=Number(1, MAX_MODULES, integer=True), metavar="N",
                   help="a session of N modules on the stand instead (DIR/SN-1.csv ... and DIR/session.json; "
                        "their truth in DIR/truth/): each its own random errors, evenly round the platter")
    p.add_argument("--fixture", type=Path, metavar="FIXTURE.json",
                   help="a session of the fixture's modules (serials and positions on the platter, "
                        "triadcal-fixture/1), each its own random errors")
    p.add_argument("--overwrite", action="store_true", help="replace a run already in DIR")
    g = p.add_argument_group("overrides")
    g.add_argument("--rate-hz", type=RATE_HZ, help="sample rate")
    g.add_argument("--noise-mg", type=RIG["noise_mg"], help="white noise of each output, mg per sample")
    g.add_argument("--angle-noise-arcsec", type=RIG["angle_noise_arcsec"])
    g.add_argument("--angle-quantum-arcsec", type=RIG["angle_quantum_arcsec"])
    g.add_argument("--angle-offset-ms", type=RIG["angle_offset_ms"],
                   help="the angles of a row were read this long before the module stamped it (METHOD.md 9)")
    g.add_argument("--clock-drift-ppm", type=RIG["clock_drift_ppm"],
                   help="the module's clock runs this fast (METHOD.md 9)")
    g.add_argument("--level-sigma-arcsec", type=RIG["level_sigma_arcsec"],
                   help="error of the level reading (default 30)")
    g.add_argument("--no-level-check", action="store_true", help="omit the extra step's level reading")
    g.add_argument("--warming-C-per-h", type=WARMING_C_PER_H, dest="warming_C_per_h",
                   help="the module warms at this rate from 25 degC and reports its temperature (the temp_C column)")
    g.add_argument("--thermal-slope", type=THERMAL_SLOPE, nargs=3, metavar=("X", "Y", "Z"),
                   help="each zero offset moves this much per degC (output units, mV by default)")
    g.add_argument("--truth", type=Path, metavar="TRUTH.json",
                   help="set the module, stand and lever-arm truth from a result-format file")
    g.add_argument("--random-truth", action="store_true",
                   help="draw the module's errors at random with the seed's Table 3 sigmas")
    g.add_argument("--stand-arcmin", type=RIG["stand_arcmin"], nargs=4,
                   metavar=("DPSI", "DTHETA", "DLAMBDA1", "DLAMBDA2"),
                   help="levelling errors and angle-sensor offsets")
    g.add_argument("--positions", type=int, choices=(6, 12, 24), help="static plan instead of the preset's motion")
    g.add_argument("--dwell-s", type=DWELL_S, help=f"dwell per static position (default {DEFAULT_DWELL_S:g} s)")
    g.add_argument("--oscillation-s", type=TIME_S, help="oscillation time of the dynamic law")
    g.add_argument("--still-s", type=TIME_S, help="still time before the dynamic law")
    add_imu_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    with_imu = imu_asked(args)
    rng = np.random.default_rng(args.seed)
    config = preset(args.preset, rng)
    changes = {"sample_rate_hz": args.rate_hz, "noise_mg": args.noise_mg,
               "angle_noise_arcsec": args.angle_noise_arcsec, "angle_quantum_arcsec": args.angle_quantum_arcsec,
               "angle_offset_ms": args.angle_offset_ms, "clock_drift_ppm": args.clock_drift_ppm,
               "level_sigma_arcsec": args.level_sigma_arcsec, "warming_C_per_h": args.warming_C_per_h,
               "bias_thermal_slope_per_C": None if args.thermal_slope is None else tuple(args.thermal_slope)}
    changes = {k: v for k, v in changes.items() if v is not None}
    if args.truth:
        changes["truth"] = truth_from_result(load_result(args.truth, "--truth"))
    elif args.random_truth:
        changes["truth"] = replace(config.truth, triad=random_triad(rng, config.K_nominal, config.W0_nominal))
    if args.no_level_check:
        changes["with_level_check"] = False
    if args.stand_arcmin:
        dpsi, dtheta, dl1, dl2 = (a * ARCMIN for a in args.stand_arcmin)
        changes["truth"] = replace(changes.get("truth", config.truth), stand=StandErrors(dpsi, dtheta, dl1, dl2))
    # the number of positions of a static preset, 0 for a dynamic one
    preset_positions = len(config.trajectory.positions_rad) if isinstance(config.trajectory, StaticPlan) else 0
    if args.dwell_s is not None and not (args.positions or preset_positions):
        raise CliError(f"preset {args.preset} is dynamic; --dwell-s applies to a static plan (add --positions)")
    if args.positions or (preset_positions and args.dwell_s is not None):
        positions = args.positions or preset_positions
        changes["trajectory"] = StaticPlan.standard(positions, dwell_s=args.dwell_s or DEFAULT_DWELL_S)
    elif args.oscillation_s is not None or args.still_s is not None:
        if not isinstance(config.trajectory, HarmonicLaw):
            raise CliError(f"preset {args.preset} is static; --oscillation-s and --still-s apply to the dynamic law")
        law = config.trajectory
        changes["trajectory"] = replace(
            law, oscillation_s=law.oscillation_s if args.oscillation_s is None else args.oscillation_s,
            still_s=law.still_s if args.still_s is None else args.still_s)
    out: Path = args.out
    present = [name for name in (*RUN_FILES, GYRO_TRUTH) if (out / name).exists()]
    if present and not args.overwrite:
        raise CliError(f"--out {out}: holds a run already ({', '.join(present)}); choose a new folder or "
                       "pass --overwrite")
    config = with_overrides(config, **changes)
    if args.modules is not None or args.fixture is not None:
        if args.truth or args.random_truth:
            raise CliError("--truth and --random-truth set one module's truth; "
                           "with --modules each module draws its own")
        return _session(args, config, rng)
    if with_imu:
        return simulate_imu_run(args, imu_config(args, config), rng, _inputs(args))
    check_outputs([*run_outputs(out / "run.csv", "--out"), ("--out", out / "truth.json")], _inputs(args),
                  folders=[("--out", out)])
    start = time.perf_counter()
    written = simulate_to_file(config, rng, out / "run.csv")  # block by block, as `import` writes
    written.truth.save(out / "truth.json")
    sim = written.meta.extra["simulated"]
    print(f"wrote {out / 'run.csv'}, {out / 'run.json'}, {out / 'truth.json'}: "
          f"{written.samples} samples, {written.duration_s:.1f} s at {config.sample_rate_hz:g} Hz; "
          f"peak rate {sim['peak_rate_deg_s']:.1f} deg/s, "
          f"peak acceleration {sim['peak_acceleration_deg_s2']:.1f} deg/s^2 "
          f"({time.perf_counter() - start:.2f} s)")
    return 0


def _session(args: argparse.Namespace, config: SimulationConfig, rng: np.random.Generator) -> int:
    fixture = session_fixture(args, config)
    out: Path = args.out
    serials = fixture.serials
    start = time.perf_counter()
    session = write_simulated_session(out, config, fixture, rng, what="--out", inputs=_inputs(args))
    run = session.runs[serials[0]]
    print(f"wrote {out / 'session.json'} and {len(fixture)} runs ({', '.join(f'{s}.csv' for s in serials)}), "
          f"their truth in {out / 'truth'}: {run.samples} samples each, {run.duration_s:.1f} s at "
          f"{config.sample_rate_hz:g} Hz ({time.perf_counter() - start:.2f} s)")
    return 0


def _inputs(args: argparse.Namespace) -> list[Named]:
    return [(flag, path) for flag, path in (("--truth", args.truth), ("--fixture", args.fixture)) if path is not None]


def session_fixture(args: argparse.Namespace, config: SimulationConfig) -> Fixture:
    """The modules of --fixture, or --modules N evenly round the platter; one line for what does not fit."""
    if args.fixture is not None:
        fixture = read_as(args.fixture, FIXTURE, "--fixture")
        if args.modules is not None and args.modules != len(fixture):
            raise CliError(f"--modules {args.modules}: the fixture {args.fixture.name} holds {len(fixture)} modules")
    else:  # --modules N, in [1, MAX_MODULES] by its option type (here and in `plan`)
        fixture = evenly(config, args.modules)
    if len(fixture) > MAX_MODULES:
        raise CliError(f"the fixture holds {len(fixture)} modules; a session takes at most {MAX_MODULES}")
    return fixture


def truth_from_result(result: CalibrationResult) -> Truth:
    """A result file as simulation truth; its delta_theta_c becomes dtheta (dlambda1 = 0)."""
    try:
        triad = result.triad()
    except ValueError as exc:
        raise CliError(f"--truth: {exc}") from None
    stand = result.values.stand or {}
    errors = StandErrors(dpsi=(stand.get("delta_psi_arcmin") or 0.0) * ARCMIN,
                         dtheta=(stand.get("delta_theta_c_arcmin") or 0.0) * ARCMIN,
                         dlambda2=(stand.get("delta_lambda2_arcmin") or 0.0) * ARCMIN)
    dR = np.array([x or 0.0 for x in (result.values.delta_R_mm or (0.0, 0.0, 0.0))]) / 1e3
    return Truth(triad, errors, dR)
