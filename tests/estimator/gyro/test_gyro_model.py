"""The gyro's physics: the reference rate against a harmonic law's analytic rate, Earth's rate, the model."""
import numpy as np
import pytest

from triadcal.estimator.errors import InputError
from triadcal.estimator.gyro.model import (
    EARTH_RATE_DPS,
    GyroParams,
    Site,
    earth_rate_dps,
    gyro_outputs,
    reference_rate,
)
from triadcal.estimator.model import ARCMIN, misalignment_matrix, platter_rate
from triadcal.estimator.trajectory import HarmonicLaw


def _analytic(law: HarmonicLaw, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    motion = law.evaluate(t)
    return motion.angle, np.degrees(platter_rate(motion.angle[:, 1], motion.rate[:, 0], motion.rate[:, 1]))


def test_reference_rate_matches_the_harmonic_laws_analytic_rate():
    law = HarmonicLaw()
    t = np.arange(0.0, law.duration_s, 1e-3)
    angles, expected = _analytic(law, t)
    got = reference_rate(t, angles)
    assert np.max(np.abs(got - expected)) < 1e-4 * 75.0   # deg/s, against a 75 deg/s peak


def test_reference_rate_is_per_second_on_unevenly_stamped_samples():
    law = HarmonicLaw()
    i = np.arange(100_000)
    t = 1e-3 * i * (1 + 1e-3 * np.sin(i / 5000.0))     # a clock that wanders by 0.1 %
    angles, expected = _analytic(law, t)
    assert np.max(np.abs(reference_rate(t, angles) - expected)) < 1e-4 * 75.0


def test_reference_rate_survives_readings_that_wrap_at_180_degrees():
    t = np.arange(0.0, 20.0, 1e-3)
    angles = np.stack([np.radians(30.0) * t, np.zeros_like(t)], axis=1)
    wrapped = (angles + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(reference_rate(t, wrapped)[:, 1], 30.0, atol=1e-9)


def test_reference_rate_refuses_times_that_do_not_increase():
    with pytest.raises(InputError, match="increase"):
        reference_rate(np.zeros(100), np.zeros((100, 2)))


def test_earth_rate_at_rest_points_up_north():
    # lambda = 0: x is up (xi), y along eta, z along zeta; zeta pointing north
    rate = earth_rate_dps(Site(latitude_deg=55.75, zeta_azimuth_deg=0.0), 0.0, 0.0)
    lat = np.radians(55.75)
    np.testing.assert_allclose(rate, EARTH_RATE_DPS * np.array([np.sin(lat), 0.0, np.cos(lat)]), atol=1e-15)
    east = earth_rate_dps(Site(latitude_deg=0.0, zeta_azimuth_deg=90.0), 0.0, 0.0)   # zeta east: north is -eta
    np.testing.assert_allclose(east, [0.0, -EARTH_RATE_DPS, 0.0], atol=1e-15)


def test_earth_rate_keeps_its_size_in_any_stand_position_and_is_zero_without_a_site():
    l1, l2 = np.linspace(-3, 3, 7), np.linspace(0, 6, 7)
    rate = earth_rate_dps(Site(40.0, 123.0), l1, l2)
    np.testing.assert_allclose(np.linalg.norm(rate, axis=1), EARTH_RATE_DPS)
    assert np.array_equal(earth_rate_dps(None, l1, l2), np.zeros((7, 3)))


def test_site_refuses_a_latitude_off_the_globe():
    with pytest.raises(InputError, match="latitude_deg"):
        Site(latitude_deg=91.0, zeta_azimuth_deg=0.0)


def test_gyro_outputs_follow_method_section_11():
    angles = {"alpha_x": 10.0, "alpha_y": -20.0, "beta_x": 5.0, "beta_z": 7.0, "gamma_y": -3.0, "gamma_z": 30.0}
    gs = np.array([[0.01, 0.02, 0.0], [0.0, -0.03, 0.01], [0.05, 0.0, 0.02]])
    params = GyroParams(Kg=[10.0, 11.0, 9.0], B=[1.0, -2.0, 0.5], angles_arcmin=angles, Gs=gs)
    rng = np.random.default_rng(1)
    omega, f = rng.normal(0, 50, (20, 3)), rng.normal(0, 1, (20, 3))
    mg = misalignment_matrix({k: v * ARCMIN for k, v in angles.items()})
    expected = np.array([params.Kg * (mg @ w + gs @ a) + params.B for w, a in zip(omega, f)])
    np.testing.assert_allclose(gyro_outputs(params, omega, f), expected)
    no_gs = GyroParams(Kg=params.Kg, B=params.B, angles_arcmin=angles)
    np.testing.assert_allclose(gyro_outputs(no_gs, omega, f), omega @ mg.T * params.Kg + params.B)


def test_gyro_params_refuse_an_unknown_angle():
    with pytest.raises(InputError, match="alpha_q"):
        GyroParams(Kg=[1, 1, 1], B=[0, 0, 0], angles_arcmin={"alpha_q": 1.0})
