"""Honest static uncertainty on stands whose angle sensors' zeros are off (issue 26).

Each stand draws its levelling (dpsi, dtheta) and its angle sensors' zeros (dlambda1,
dlambda2) from the normal laws its sidecar states (default levelling 10', zeros 6',
per-reading 0.5'; the readings themselves exact), with a Table 3 module and a level
reading of 0.5' (unless --no-level-reading). The static-12 run's stated u against the truth:
RMS((estimate - truth) / u) pooled over K, W0 and the angles, and per parameter. Target:
pooled 0.85-1.15, each at most 1.5.

The sidecar is written as JSON, so a budget that does not know `angle_zero_sigma_arcmin`
runs the very same stands. With --dynamic the dynamic method runs on the same stands (the
seed's law) and prints a digest of its values and sigmas, to compare before and after.

Run: .venv/bin/python benchmarks/angle_zeros.py [--stands 20] [--levelling-arcmin 10] [--zero-arcmin 6]
     [--no-level-reading] [--dynamic]
"""
from __future__ import annotations

import argparse
import hashlib
import os
from dataclasses import dataclass, replace
from functools import partial
from multiprocessing import Pool

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per worker process
import numpy as np  # noqa: E402

from triadcal.estimator.dynamic import calibrate_dynamic  # noqa: E402
from triadcal.estimator.model import AXES, MISALIGNMENT_NAMES  # noqa: E402
from triadcal.estimator.simulate import (  # noqa: E402
    SimulatedRun,
    SimulationConfig,
    Truth,
    drawn_stand,
    random_triad,
    simulate,
)
from triadcal.estimator.static import calibrate_static  # noqa: E402
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan, Trajectory  # noqa: E402

NAMES = (*(f"K_{a}" for a in AXES), *(f"W0_{a}" for a in AXES), *MISALIGNMENT_NAMES)


@dataclass(frozen=True)
class StandSpec:
    levelling_arcmin: float = 10.0
    zero_arcmin: float = 6.0
    reading_arcmin: float = 0.5
    level_reading: bool = True

    def sidecar(self) -> dict[str, float]:
        return {"levelling_sigma_arcmin": self.levelling_arcmin, "angle_sensor_sigma_arcmin": self.reading_arcmin,
                "angle_zero_sigma_arcmin": self.zero_arcmin}


def simulated(spec: StandSpec, seed: int, trajectory: Trajectory, sample_rate_hz: float) -> SimulatedRun:
    """Stand `seed` (the same stand and module for either trajectory), run on `trajectory`."""
    rng = np.random.default_rng((26, seed))
    stand = drawn_stand(rng, spec.levelling_arcmin, spec.zero_arcmin)
    config = SimulationConfig(Truth(random_triad(rng), stand, rng.normal(0.0, 10.0, 3) / 1e3), trajectory,
                              sample_rate_hz=sample_rate_hz, with_level_check=spec.level_reading)
    sim = simulate(config, np.random.default_rng((26, seed, 1)))
    return replace(sim, run=replace(sim.run, meta=replace(sim.run.meta, extra={**sim.run.meta.extra,
                                                                                "stand_accuracy": spec.sidecar()})))


def static_ratios(spec: StandSpec, seed: int) -> list[float]:
    sim = simulated(spec, seed, StaticPlan.standard(12, dwell_s=60.0), 100.0)
    result, truth = calibrate_static(sim.run), sim.truth.flat()
    return [(result.flat()[n] - truth[n]) / result.flat_sigma()[n] for n in NAMES]


def dynamic_digest(spec: StandSpec, seed: int) -> str:
    result = calibrate_dynamic(simulated(spec, seed, HarmonicLaw(), 1000.0).run)
    numbers = sorted((n, v) for n, v in result.flat().items() if v is not None)
    numbers += sorted((n, s) for n, s in result.flat_sigma().items() if s is not None)
    return hashlib.sha256(repr(numbers).encode()).hexdigest()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stands", type=int, default=20)
    parser.add_argument("--levelling-arcmin", type=float, default=StandSpec.levelling_arcmin)
    parser.add_argument("--zero-arcmin", type=float, default=StandSpec.zero_arcmin)
    parser.add_argument("--no-level-reading", action="store_true", help="runs without the extra step's reading")
    parser.add_argument("--dynamic", action="store_true", help="also the dynamic method's digest on the same stands")
    parser.add_argument("--processes", type=int, default=2)
    args = parser.parse_args()
    spec = StandSpec(args.levelling_arcmin, args.zero_arcmin, level_reading=not args.no_level_reading)
    seeds = range(args.stands)
    with Pool(args.processes) as pool:
        ratios = np.array(pool.map(partial(static_ratios, spec), seeds))
        per = np.sqrt(np.mean(ratios**2, axis=0))
        reading = "a level reading" if spec.level_reading else "no level reading"
        print(f"static-12 on {args.stands} stands (levelling {spec.levelling_arcmin:g}', zeros {spec.zero_arcmin:g}', "
              f"per-reading {spec.reading_arcmin:g}', as stated; {reading}):")
        print(f"  pooled RMS(error/u) {np.sqrt(np.mean(ratios**2)):.2f}; per parameter "
              f"{per.min():.2f}-{per.max():.2f} (worst {NAMES[int(np.argmax(per))]})")
        print("  " + ", ".join(f"{n} {v:.2f}" for n, v in zip(NAMES, per)))
        if args.dynamic:
            digests = "".join(pool.map(partial(dynamic_digest, spec), seeds))
            print(f"dynamic on the same {args.stands} stands: digest of values and sigmas "
                  f"{hashlib.sha256(digests.encode()).hexdigest()[:16]}")


if __name__ == "__main__":
    main()
