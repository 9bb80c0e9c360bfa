import numpy as np
import pytest

from triadcal.estimator.model import ARCMIN, ARCSEC
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.simulate import PRESETS, TABLE3_SIGMA, preset, random_triad, simulate, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan


def _short(config, **changes):
    law = HarmonicLaw(still_s=2.0, oscillation_s=8.0, ramp_s=3.0)
    return with_overrides(config, trajectory=law, **changes)


def test_same_seed_gives_the_same_run_and_another_seed_another():
    a = simulate(_short(preset("table4-exp1", None)), np.random.default_rng(5)).run
    b = simulate(_short(preset("table4-exp1", None)), np.random.default_rng(5)).run
    c = simulate(_short(preset("table4-exp1", None)), np.random.default_rng(6)).run
    np.testing.assert_array_equal(a.outputs, b.outputs)
    assert not np.allclose(a.outputs, c.outputs)


def test_white_noise_has_the_set_level_in_mg():
    config = with_overrides(preset("static-12", np.random.default_rng(0)),
                            trajectory=StaticPlan.standard(6, dwell_s=50.0), noise_mg=15.0)
    run = simulate(config, np.random.default_rng(1)).run
    first_dwell = run.outputs[100:4900]  # 100 Hz, inside the first dwell
    noise_mg = first_dwell.std(axis=0) / config.truth.triad.K * 1e3
    np.testing.assert_allclose(noise_mg, 15.0, rtol=0.05)


def test_table4_presets_hold_the_seed_values():
    truth = simulate(_short(preset("table4-exp1", None)), np.random.default_rng(0)).truth.flat()
    assert truth["delta_psi"] == pytest.approx(30.0)
    assert truth["delta_theta_c"] == pytest.approx(-20.0)
    assert truth["delta_lambda2"] == pytest.approx(0.0)
    assert (truth["dR_x"], truth["dR_y"], truth["dR_z"]) == pytest.approx((15.0, 9.0, 5.0))
    assert truth["W0_x"] == pytest.approx(1500 + 0.010 * 174)
    assert truth["K_z"] == pytest.approx(174 * (1 - 0.015))
    assert truth["gamma_z"] == pytest.approx(-30.0)
    exp2 = preset("table4-exp2", None)
    assert exp2.truth.stand.dpsi / ARCMIN == pytest.approx(-60.0)
    assert exp2.sample_rate_hz == 1000.0 and exp2.imperfections.noise_mg == 15.0
    offsets = preset("table4-exp1-offsets", None).truth
    exp1 = preset("table4-exp1", None).truth
    assert offsets.as_result().flat()["gamma_z"] == exp1.as_result().flat()["gamma_z"]
    assert np.array_equal(offsets.triad.K, exp1.triad.K) and np.array_equal(offsets.delta_R_m, exp1.delta_R_m)
    assert offsets.stand.dtheta_c / ARCMIN == pytest.approx(-16.0)  # -20' + 4'
    assert offsets.stand.level_check / ARCMIN == pytest.approx(24.0)  # what the extra step reads: 30' - 6'


def test_every_preset_builds_and_names_its_truth():
    for name in PRESETS:
        config = preset(name, np.random.default_rng(1))
        assert config.trajectory.duration_s > 0
        assert config.truth.triad.K.shape == (3,)
    with pytest.raises(KeyError, match="unknown preset"):
        preset("nope", None)


def test_truth_round_trips_through_the_result_format(tmp_path):
    sim = simulate(_short(preset("table5-like", None)), np.random.default_rng(0))
    sim.truth.save(tmp_path / "truth.json")
    again = CalibrationResult.load(tmp_path / "truth.json")
    assert again == sim.truth
    assert again.flat()["gamma_y"] == pytest.approx(143.0)


def test_random_truth_draws_with_table3_sigmas():
    rng = np.random.default_rng(7)
    triads = [random_triad(rng) for _ in range(400)]
    dk = np.array([t.K / 174 - 1 for t in triads]).ravel() * 100
    dw0 = np.array([(t.W0 - 1500) / 174 for t in triads]).ravel() * 1e3
    angles = np.degrees(np.array([list(t.misalignment().values()) for t in triads]).ravel())
    assert dk.std() == pytest.approx(TABLE3_SIGMA["K_percent"], rel=0.1)
    assert dw0.std() == pytest.approx(TABLE3_SIGMA["W0_mg"], rel=0.1)
    assert angles.std() == pytest.approx(TABLE3_SIGMA["angle_deg"], rel=0.1)


def test_angle_offset_clock_drift_quantisation_and_noise():
    base = _short(preset("table4-exp1", None), noise_mg=0.0)
    ideal = simulate(base, np.random.default_rng(0)).run
    delayed = simulate(with_overrides(base, angle_offset_ms=1.0), np.random.default_rng(0))
    # The angles of a row were read 1 ms (one sample) before the module's stamp.
    np.testing.assert_allclose(delayed.run.angles_rad[1:], ideal.angles_rad[:-1], atol=1e-12)
    np.testing.assert_array_equal(delayed.run.outputs, ideal.outputs)
    assert delayed.truth.values.timing == {"offset_ms": 1.0, "drift_ppm": 0.0}
    # A module clock 1e5 ppm (10 %) fast: the row it stamps 10n ms holds the force of true time
    # 10n (1 - 0.1) = 9n ms. In the motion (3-5 s), where the two differ.
    fast = simulate(with_overrides(base, clock_drift_ppm=1e5), np.random.default_rng(0)).run
    np.testing.assert_allclose(fast.outputs[3000:5000:10], ideal.outputs[2700:4500:9], atol=1e-9)
    assert np.abs(fast.outputs[3000:5000:10] - ideal.outputs[3000:5000:10]).max() > 1.0   # mV
    np.testing.assert_array_equal(fast.angles_rad, ideal.angles_rad)
    q = 2.0
    quantised = simulate(with_overrides(base, angle_quantum_arcsec=q), np.random.default_rng(0)).run
    steps = quantised.angles_rad / (q * ARCSEC)
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    noisy = simulate(with_overrides(base, angle_noise_arcsec=5.0), np.random.default_rng(0)).run
    assert (noisy.angles_rad - ideal.angles_rad).std() / ARCSEC == pytest.approx(5.0, rel=0.05)


def test_level_reading_is_dpsi_minus_dlambda2_with_the_level_error():
    config = _short(preset("table4-exp2", None))
    readings = [simulate(with_overrides(config, sample_rate_hz=10.0), np.random.default_rng(s)).run.meta.level_check
                for s in range(200)]
    values = np.array([r.delta_psi_minus_delta_lambda2_arcmin for r in readings])
    assert values.mean() == pytest.approx(-60.0, abs=0.1)
    assert values.std() == pytest.approx(0.5, rel=0.15)  # 30 arcsec
    assert readings[0].sigma_arcmin == pytest.approx(0.5)
    none = simulate(with_overrides(config, with_level_check=False, sample_rate_hz=10.0), np.random.default_rng(0))
    assert none.run.meta.level_check is None
