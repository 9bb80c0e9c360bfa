"""Seed claim 3: the dynamic results do not depend on the stand's levelling (within +-1 deg),
while the static method's do."""
from dataclasses import replace

import numpy as np

from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.model import ARCMIN, MISALIGNMENT_NAMES, StandErrors
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import calibrate_static
from triadcal.estimator.trajectory import StaticPlan

SENSOR = ("K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z") + MISALIGNMENT_NAMES
LEVELLINGS = ((0.0, 0.0), (-55.0, 45.0), (58.0, -60.0))   # (dpsi, dtheta) in arcmin


def _run(config, dpsi, dtheta, seed):
    stand = StandErrors(dpsi=dpsi * ARCMIN, dtheta=dtheta * ARCMIN)
    return simulate(replace(config, truth=replace(config.truth, stand=stand)), np.random.default_rng(seed))


def test_dynamic_results_do_not_depend_on_levelling():
    config = preset("table4-exp1", np.random.default_rng(0))
    config = replace(with_overrides(config, sample_rate_hz=500.0),
                     trajectory=replace(config.trajectory, oscillation_s=40.0))
    results = [(calibrate_dynamic(_run(config, dpsi, dtheta, seed=21).run), dpsi, dtheta)
               for dpsi, dtheta in LEVELLINGS]
    reference = results[0][0]
    for result, dpsi, dtheta in results[1:]:
        for name in SENSOR:
            # Same noise, different levelling: the sensor estimates move by a small part of their sigma.
            shift = abs(result.flat()[name] - reference.flat()[name]) / reference.flat_sigma()[name]
            assert shift < 0.3, (name, dpsi, dtheta, shift)
        # and the levelling itself is estimated.
        stand = result.flat()
        assert abs(stand["delta_psi"] - dpsi) < 3 * result.flat_sigma()["delta_psi"]
        assert abs(stand["delta_theta_c"] - dtheta) < 3 * result.flat_sigma()["delta_theta_c"]


def test_static_results_do_depend_on_levelling():
    config = preset("table4-exp1", np.random.default_rng(0))
    config = replace(with_overrides(config, sample_rate_hz=100.0), trajectory=StaticPlan.standard(12, dwell_s=10.0))
    results = [calibrate_static(_run(config, dpsi, dtheta, seed=21).run) for dpsi, dtheta in LEVELLINGS]
    reference = results[0]
    for result in results[1:]:
        shifts = {n: abs(result.flat()[n] - reference.flat()[n]) / reference.flat_sigma()[n] for n in SENSOR}
        # Far beyond the stated u (type A and B: its angle sensors' zeros too, METHOD.md section 10).
        assert max(shifts.values()) > 10, shifts
