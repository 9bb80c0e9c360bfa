"""The gyro's Cramér–Rao bound: its Jacobian against finite differences of the simulator, the bound
against the spread of the dynamic gyro estimator over noise draws on a tiny run, and the
accelerometers' bound as the prior of dlambda2 and the clocks."""
import dataclasses

import numpy as np
import pytest

from triadcal.estimator.crlb import cramer_rao
from triadcal.estimator.gyro.crlb import NUISANCE_NAMES, gyro_cramer_rao, output_jacobian
from triadcal.estimator.gyro.dynamic import DynamicGyroEstimator, SharedFrame, parameters
from triadcal.estimator.gyro.model import GyroParams, Site, gyro_outputs
from triadcal.estimator.gyro.results import flat, from_flat
from triadcal.estimator.gyro.simulate import DEFAULT_GYRO_SPEC, GyroSimulation, random_gyro, true_rate_dps
from triadcal.estimator.model import ARCMIN, StandErrors
from triadcal.estimator.simulate import VirtualRig, preset

SITE = Site(latitude_deg=55.75, zeta_azimuth_deg=30.0)


def _tiny(sample_rate_hz: float = 20.0):
    rng = np.random.default_rng(7)
    config = preset("table4-exp1", rng)
    stand = StandErrors(dpsi=30 * ARCMIN, dtheta=-20 * ARCMIN, dlambda2=3 * ARCMIN)
    config = dataclasses.replace(config, truth=dataclasses.replace(config.truth, stand=stand),
                                 sample_rate_hz=sample_rate_hz)
    return config, GyroSimulation(random_gyro(rng), site=SITE)


def _outputs(config, params: GyroParams, t, site=SITE):
    return gyro_outputs(params, true_rate_dps(config, t, site), VirtualRig(config, None).specific_force(t))


def test_the_jacobian_is_the_simulators_derivative():
    config, gyro = _tiny()
    t = np.linspace(12.0, 90.0, 40)
    jac = output_jacobian(config, gyro, t)
    truth = flat(gyro.truth)
    f = VirtualRig(config, None).specific_force(t)
    for k, name in enumerate(truth):
        h = 1e-4 * max(abs(truth[name]), 1.0)
        up, down = (from_flat({**truth, name: truth[name] + s}, with_gs=True) for s in (h, -h))
        numeric = (_outputs(config, up, t) - _outputs(config, down, t)) / (2 * h)
        assert jac[:, :, k] == pytest.approx(numeric, rel=1e-6, abs=1e-9), name
    # dlambda2 (arcmin): the true zero moved
    h = 1e-2
    moved = [dataclasses.replace(config, truth=dataclasses.replace(config.truth, stand=dataclasses.replace(
        config.truth.stand, dlambda2=config.truth.stand.dlambda2 + s * ARCMIN))) for s in (h, -h)]
    numeric = (_outputs(moved[0], gyro.truth, t) - _outputs(moved[1], gyro.truth, t)) / (2 * h)
    assert jac[:, :, 21] == pytest.approx(numeric, rel=1e-5, abs=1e-7)
    # the offset (ms): the rate a lag later, f held
    dt = 1e-4
    numeric = (gyro_outputs(gyro.truth, true_rate_dps(config, t + dt, SITE), f)
               - gyro_outputs(gyro.truth, true_rate_dps(config, t - dt, SITE), f)) / (2 * dt) * 1e-3
    assert jac[:, :, 22] == pytest.approx(numeric, rel=1e-5, abs=1e-7)
    assert jac[:, :, 23] == pytest.approx(-t[:, None] * numeric * 1e-3, rel=1e-5, abs=1e-7)


def test_the_bound_is_the_spread_of_the_estimator_over_noise_draws():
    # 2000 samples, 300 draws of the gyro's noise; the frame known (accel None in the bound)
    config, gyro = _tiny()
    t = config.sample_times()
    readings = VirtualRig(config, None).angle_readings(t)
    clean = _outputs(config, gyro.truth, t)
    stand = config.truth.stand
    frame = SharedFrame(dlambda2=stand.dlambda2, dpsi=stand.dpsi, dtheta_c=stand.dtheta_c,
                        lever_arm_m=tuple(config.lever_arm_m))
    rng = np.random.default_rng(11)
    errors = []
    truth = flat(gyro.truth)
    for _ in range(300):
        estimator = DynamicGyroEstimator(DEFAULT_GYRO_SPEC, SITE, config.g)
        noisy = clean + rng.normal(0.0, gyro.noise_dps, clean.shape) * gyro.truth.Kg
        estimator.update(t, readings, noisy, frame)
        estimator.finish(frame)
        values, _ = parameters(*estimator.coefficients()[:2])
        errors.append([values[name] - truth[name] for name in truth])
    spread = np.std(np.array(errors), axis=0)
    bound = gyro_cramer_rao(config, gyro, None).sigma
    ratio = spread / np.array([bound[name] for name in truth])
    # 300 draws: a standard deviation is known to 4 %; the derivative window's smoothing of the
    # reference rate (0.25 s at 20 Hz) is a bias, not a spread
    assert np.sqrt(np.mean(ratio**2)) == pytest.approx(1.0, abs=0.05)
    assert np.all((ratio > 0.85) & (ratio < 1.15)), dict(zip(truth, ratio.round(3)))


def test_the_accelerometers_bound_is_the_prior_of_dlambda2_and_the_clocks():
    config, gyro = _tiny(50.0)
    accel = cramer_rao(config)
    known, shared = gyro_cramer_rao(config, gyro, None), gyro_cramer_rao(config, gyro, accel)
    assert shared.names == tuple(flat(gyro.truth)) and shared.fisher.shape == (24, 24)
    for name in known.names:
        assert shared.sigma[name] >= known.sigma[name] * (1 - 1e-9)
    # the gyro cannot tell dlambda2 from gamma_y and gamma_z: they carry the accelerometers' bound whole
    for name in ("gamma_y", "gamma_z"):
        assert shared.sigma[name] == pytest.approx(np.hypot(known.sigma[name], accel.sigma["delta_lambda2"]), rel=0.05)
    # without the level reading the accelerometers do not observe dlambda2, and the gyro's data hardly
    # do (through Gs f and Earth's rate only): gamma_y and gamma_z are not observable, or no better than degrees
    no_level = dataclasses.replace(config, with_level_check=False)
    blind = gyro_cramer_rao(no_level, gyro, cramer_rao(no_level))
    for name in ("gamma_y", "gamma_z"):
        assert blind.sigma[name] is None or blind.sigma[name] > 100.0
    assert blind.sigma["Kg_x"] == pytest.approx(shared.sigma["Kg_x"], rel=0.05)
    assert NUISANCE_NAMES == ("delta_lambda2", "offset_ms", "drift_ppm")
