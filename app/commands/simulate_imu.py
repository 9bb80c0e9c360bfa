"""`triadcal simulate --imu`: a virtual IMU, a gyro triad beside the virtual accelerometers
(estimator/gyro/simulate.py), and the rate-table plan its stand turns with --rate-table."""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from triadcal.app.commands.errors import CliError
from triadcal.app.commands.option_types import Number
from triadcal.app.commands.plan import DEFAULT_PEAK_ACC_DEG_S2, DEFAULT_PEAK_RATE_DEG_S
from triadcal.estimator.atomic import Named, check_outputs
from triadcal.estimator.errors import InputError
from triadcal.estimator.gyro.model import Site
from triadcal.estimator.gyro.rate_table import RateTablePlan
from triadcal.estimator.gyro.results import GyroResult, GyroUncertainty, flat
from triadcal.estimator.gyro.runfile import write_gyro_run
from triadcal.estimator.gyro.simulate import DEFAULT_NOISE_DPS, GyroSimulation, random_gyro, simulate_imu
from triadcal.estimator.limits import StandLimits
from triadcal.estimator.model import DEG
from triadcal.estimator.runfile import run_outputs
from triadcal.estimator.simulate import SimulationConfig

GYRO_TRUTH = "gyro_truth.json"
# A MEMS gyro's noise is some 0.1 deg/s per sample; ten times the rate table's slowest turn is beyond any.
GYRO_NOISE_DPS = Number(0.0, 200.0, "deg/s")
LATITUDE_DEG = Number(-90.0, 90.0, "deg")
AZIMUTH_DEG = Number(-360.0, 360.0, "deg")
# The seed's stand (Table 4's law needs 75.4 deg/s and 25.1 deg/s^2): the rate-table plan fits inside it.
TABLE4_LIMITS = StandLimits(DEFAULT_PEAK_RATE_DEG_S * DEG, DEFAULT_PEAK_ACC_DEG_S2 * DEG)


def add_imu_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("a virtual IMU (METHOD.md section 11)")
    g.add_argument("--imu", action="store_true",
                   help="a gyro triad beside the accelerometers: the run's gx_,gy_,gz_ columns, the sidecar's "
                        f"gyro block, and its truth in DIR/{GYRO_TRUTH} (gyro-triad-result/1)")
    g.add_argument("--rate-table", action="store_true",
                   help="with --imu: turn each axis at 20 and 60 deg/s both ways (the rate-table plan, "
                        "451 s) instead of the preset's motion")
    g.add_argument("--gyro-noise-dps", type=GYRO_NOISE_DPS,
                   help=f"with --imu: the gyro's white noise per sample (default {DEFAULT_NOISE_DPS:g} deg/s)")
    g.add_argument("--site", type=float, nargs=2, metavar=("LATITUDE_DEG", "ZETA_AZIMUTH_DEG"),
                   help="with --imu: where the stand stands (Earth's rate enters the gyro; the sidecar's site)")


def imu_asked(args: argparse.Namespace) -> bool:
    """--imu, or one of its options without it (refused in one line)."""
    dependent = [flag for flag, value in (("--rate-table", args.rate_table), ("--gyro-noise-dps", args.gyro_noise_dps),
                                          ("--site", args.site)) if value not in (None, False)]
    if dependent and not args.imu:
        raise CliError(f"{dependent[0]} sets the virtual gyro; add --imu")
    if args.imu and (args.modules is not None or args.fixture is not None):
        raise CliError("--imu simulates one module; drop --modules/--fixture")
    return bool(args.imu)


def _site(values: list[float] | None) -> Site | None:
    if values is None:
        return None
    try:
        return Site(LATITUDE_DEG(str(values[0])), AZIMUTH_DEG(str(values[1])))
    except (InputError, argparse.ArgumentTypeError) as exc:
        raise CliError(f"--site: {exc}") from None


def imu_config(args: argparse.Namespace, config: SimulationConfig) -> SimulationConfig:
    """The preset's configuration, turned by the rate-table plan with --rate-table."""
    if not args.rate_table:
        return config
    if args.positions or args.dwell_s is not None or args.oscillation_s is not None or args.still_s is not None:
        raise CliError("--rate-table is its own motion; drop --positions, --dwell-s, --oscillation-s and --still-s")
    return dataclasses.replace(config, trajectory=RateTablePlan.standard(TABLE4_LIMITS))


def simulate_imu_run(args: argparse.Namespace, config: SimulationConfig, rng: np.random.Generator,
                     inputs: list[Named]) -> int:
    out: Path = args.out
    site = _site(args.site)
    check_outputs([*run_outputs(out / "run.csv", "--out"), ("--out", out / "truth.json"), ("--out", out / GYRO_TRUTH)],
                  inputs, folders=[("--out", out)])
    start = time.perf_counter()
    noise = DEFAULT_NOISE_DPS if args.gyro_noise_dps is None else args.gyro_noise_dps
    imu = simulate_imu(config, GyroSimulation(random_gyro(rng), noise_dps=noise, site=site), rng)
    write_gyro_run(out / "run.csv", imu.run)
    imu.accel.truth.save(out / "truth.json")
    truth = GyroResult("truth", imu.truth, {name: GyroUncertainty(0.0) for name in flat(imu.truth)},
                       imu.run.run.meta.output_unit, "the virtual gyro's true values",
                       imu.run.run.duration_s, imu.run.run.samples)
    truth.save(out / GYRO_TRUTH)
    run = imu.run.run
    print(f"wrote {out / 'run.csv'} (with gyro columns), {out / 'run.json'}, {out / 'truth.json'}, "
          f"{out / GYRO_TRUTH}: {run.samples} samples, {run.duration_s:.1f} s at {config.sample_rate_hz:g} Hz"
          f"{', the rate-table plan' if args.rate_table else ''}; gyro noise {noise:g} deg/s"
          f"{'' if site is None else f', site {site.latitude_deg:g} deg N'} ({time.perf_counter() - start:.2f} s)")
    return 0
