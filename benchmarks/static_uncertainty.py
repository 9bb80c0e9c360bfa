"""Honest static uncertainty (issue 12), measured against the simulator's truth.

1. 20 seeds of static-12 on stands misleveled by draws of N(0, 2') that state 2' (angle
   readings exact, stated 0'): RMS((estimate - truth)/u) of W0 and the angles with u the
   type A part only (before) and the combined u (after).
2. table5-like's static run (dpsi -30', dtheta 40'), 20 seeds: verdicts at k = 2 that say
   pass while the truth lies outside U.
3. The static run on a stand misleveled 30'/-20' (sensor offsets 4'/6') corrected by the
   dynamic run's levelling: worst W0 (mg) and angle (arcmin) errors, plain and corrected.

Run: .venv/bin/python benchmarks/static_uncertainty.py
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from triadcal.estimator.deviation import deviation
from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.levelling import StandCorrection
from triadcal.estimator.model import ARCMIN, MISALIGNMENT_NAMES, StandErrors
from triadcal.estimator.requirements import RequirementStatus, stand_requirements
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan
from triadcal.estimator.uncertainty import StandAccuracy
from triadcal.estimator.verdict import judge

NAMES = ("W0_x", "W0_y", "W0_z", *MISALIGNMENT_NAMES)


def static_on(config, rng, dwell_s, **changes):
    return simulate(with_overrides(config, trajectory=StaticPlan.standard(12, dwell_s=dwell_s), **changes), rng)


def normalised_errors(seeds=20):
    before, after = [], []
    for seed in range(seeds):
        rng = np.random.default_rng(100 + seed)
        config = preset("static-12", rng)
        stand = StandErrors(dpsi=rng.normal(0, 2.0) * ARCMIN, dtheta=rng.normal(0, 2.0) * ARCMIN)
        sim = static_on(replace(config, truth=replace(config.truth, stand=stand)), rng, 60.0,
                        stand_accuracy=StandAccuracy(2.0, 0.0, stated=True))
        result = calibrate_static(sim.run)
        for name in NAMES:
            error = result.flat()[name] - sim.truth.flat()[name]
            before.append(error / result.uncertainty_budget.parameters[name].type_a)
            after.append(error / result.flat_sigma()[name])
    return float(np.sqrt(np.mean(np.square(before)))), float(np.sqrt(np.mean(np.square(after))))


def wrong_passes(seeds=20):
    wrong = passes = 0
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        sim = static_on(preset("table5-like", rng), rng, 30.0)
        for v in judge(calibrate_static(sim.run), sim.run.meta.nominal(), stand_requirements(),
                       truth=sim.truth):
            if v.status is RequirementStatus.PASS:
                passes += 1
                wrong += not v.truth_inside
    return passes, wrong


def corrected_errors():
    rng = np.random.default_rng(11)
    config = preset("table4-exp1-offsets", rng)
    dynamic = calibrate_dynamic(simulate(config, rng).run)
    sim = static_on(config, rng, 30.0)
    nominal, truth = sim.run.meta.nominal(), sim.truth.flat()
    out = {}
    correction = StandCorrection.from_result(dynamic)
    for label, result in (("static", calibrate_static(sim.run)),
                          ("static corrected", calibrate_static(sim.run, correction=correction))):
        w0 = max(abs(deviation(n, result.flat()[n], nominal) - deviation(n, truth[n], nominal))
                 for n in ("W0_x", "W0_y", "W0_z"))
        angles = max(abs(result.flat()[n] - truth[n]) for n in MISALIGNMENT_NAMES)
        out[label] = (w0, angles)
    return out


if __name__ == "__main__":
    before, after = normalised_errors()
    print(f"1. static-12, levelling N(0, 2'), 20 seeds: RMS(err/u) of W0 and angles: type A only {before:.2f}, "
          f"combined u {after:.2f}")
    passes, wrong = wrong_passes()
    print(f"2. table5-like static, 20 seeds, k = 2: {passes} verdicts pass, {wrong} of them with the truth outside U")
    for label, (w0, angles) in corrected_errors().items():
        print(f"3. misleveled 30'/-20': {label}: worst W0 error {w0:.3f} mg, worst angle error {angles:.2f}'")
