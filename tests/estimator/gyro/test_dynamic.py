"""The dynamic gyro method on a simulated IMU on the Table 4 stand: every gyro parameter within 3 sigma,
the accelerometer filter's timing and stand used, live snapshots, and the accelerometers' results
unchanged by the gyro's columns."""
import dataclasses

import numpy as np
import pytest

from triadcal.estimator.dynamic import calibrate_dynamic
from triadcal.estimator.errors import InputError
from triadcal.estimator.gyro.dynamic import SharedFrame, calibrate_gyro_dynamic
from triadcal.estimator.gyro.model import Site
from triadcal.estimator.gyro.results import flat
from triadcal.estimator.gyro.runfile import GyroRun, write_gyro_run
from triadcal.estimator.gyro.simulate import GyroSimulation, random_gyro, simulate_imu
from triadcal.estimator.runfile import read_run, write_run
from triadcal.estimator.simulate import drawn_stand, preset, simulate, with_overrides

SITE = Site(latitude_deg=55.75, zeta_azimuth_deg=30.0)
SAMPLE_RATE_HZ = 200.0      # a fifth of the benchmark's: the test stays well under a minute


def _config(seed: int):
    rng = np.random.default_rng(seed)
    config = preset("table4-exp1", rng)
    truth = dataclasses.replace(config.truth, stand=drawn_stand(rng, 2.0, 2.0))
    config = dataclasses.replace(config, truth=truth, sample_rate_hz=SAMPLE_RATE_HZ)
    # the angles lag by 12 ms and the module's clock runs 150 ppm slow: the timing the filter shares
    return with_overrides(config, angle_offset_ms=12.0, clock_drift_ppm=-150.0), rng


def _imu(seed: int):
    config, rng = _config(seed)
    return simulate_imu(config, GyroSimulation(random_gyro(rng), site=SITE), rng)


def _normalised_errors(imu, result) -> np.ndarray:
    estimate, truth, sigma = flat(result.params), flat(imu.truth), flat(result.sigma())
    return np.array([(estimate[name] - truth[name]) / sigma[name] for name in estimate])


@pytest.fixture(scope="module")
def two_seeds():
    out = []
    for seed in (0, 1):
        imu = _imu(seed)
        accel = calibrate_dynamic(imu.run.run)
        out.append((imu, accel, calibrate_gyro_dynamic(imu.run, accel)))
    return out


def test_every_gyro_parameter_within_3_sigma_of_the_truth(two_seeds):
    for imu, _, calibration in two_seeds:
        z = _normalised_errors(imu, calibration.result)
        assert len(z) == 21
        assert np.all(np.abs(z) < 3.0), z


def _held_timing(accel, offset_ms: float | None = None):
    """accel with its clocks given, not estimated (sigma 0: the gyro does not refine them)."""
    values = accel.values if offset_ms is None else accel.values.with_flat({"offset_ms": offset_ms, "drift_ppm": 0.0})
    return dataclasses.replace(accel, values=values, sigma=accel.sigma.with_flat({"offset_ms": 0.0, "drift_ppm": 0.0}))


def test_the_accelerometer_filters_timing_is_what_aligns_the_gyro(two_seeds):
    imu, accel, _ = two_seeds[0]
    z_filter = _normalised_errors(imu, calibrate_gyro_dynamic(imu.run, _held_timing(accel)).result)
    z_none = _normalised_errors(imu, calibrate_gyro_dynamic(imu.run, _held_timing(accel, offset_ms=0.0)).result)
    assert np.all(np.abs(z_filter) < 3.0)
    assert np.max(np.abs(z_none)) > 10.0     # the 12 ms lag, uncorrected


def test_the_gyros_own_data_refine_the_lag(two_seeds):
    # the filter's timing taken with its sigmas: the gyro pulls a lag the filter missed by 2 ms back in
    imu, accel, _ = two_seeds[0]
    shifted = dataclasses.replace(accel, values=accel.values.with_flat({"offset_ms": accel.flat()["offset_ms"] + 2.0}))
    assert np.all(np.abs(_normalised_errors(imu, calibrate_gyro_dynamic(imu.run, shifted).result)) < 3.0)
    held = _held_timing(shifted)
    assert np.max(np.abs(_normalised_errors(imu, calibrate_gyro_dynamic(imu.run, held).result))) > 3.0


def test_the_filters_angle_zero_puts_mg_in_the_accelerometers_frame(two_seeds):
    # dlambda2 turns the reference rate about x: without it gamma_y and gamma_z take it whole
    imu, accel, calibration = two_seeds[0]
    zero = dataclasses.replace(accel, values=accel.values.with_flat({"delta_lambda2": 0.0}))
    moved = flat(calibrate_gyro_dynamic(imu.run, zero).result.params)
    kept = flat(calibration.result.params)
    dlambda2 = accel.flat()["delta_lambda2"]
    assert abs(dlambda2) > 0.5
    assert moved["gamma_y"] - kept["gamma_y"] == pytest.approx(-dlambda2, abs=0.02 * abs(dlambda2))
    assert moved["gamma_z"] - kept["gamma_z"] == pytest.approx(-dlambda2, abs=0.02 * abs(dlambda2))


def test_the_live_snapshots_end_at_the_result(two_seeds):
    _, _, calibration = two_seeds[0]
    track = calibration.track
    assert len(track) >= 3
    assert all(a.t_s < b.t_s for a, b in zip(track, track[1:]))
    assert track[-1].values == pytest.approx(flat(calibration.result.params), rel=1e-12)
    # the sigmas shrink as the run goes on (the first snapshot has about a third of the rows)
    assert track[-1].sigma["Kg_x"] < 0.8 * track[0].sigma["Kg_x"]


def test_a_run_without_motion_that_separates_the_parameters_is_refused_in_one_line(two_seeds):
    imu, accel, _ = two_seeds[0]
    still = 2000   # the first 10 s: regime I, the platter still
    run = dataclasses.replace(imu.run.run, t=imu.run.run.t[:still], angles_rad=imu.run.run.angles_rad[:still],
                              outputs=imu.run.run.outputs[:still])
    with pytest.raises(InputError, match="does not separate"):
        calibrate_gyro_dynamic(GyroRun(run, imu.run.gyro[:still], imu.run.spec, SITE), accel)


def test_a_run_without_gyro_columns_is_refused(two_seeds):
    imu, accel, _ = two_seeds[0]
    with pytest.raises(InputError, match="gyro columns"):
        calibrate_gyro_dynamic(GyroRun(imu.run.run, None, None), accel)


def test_the_accelerometers_results_are_unchanged_by_the_gyro_columns(tmp_path):
    config, rng = _config(2)
    imu = simulate_imu(config, GyroSimulation(random_gyro(rng), site=SITE), rng)
    plain, plain_rng = _config(2)
    random_gyro(plain_rng)                  # the same draws, the gyro's samples left out
    accel_only = simulate(plain, plain_rng)
    assert np.array_equal(accel_only.run.outputs, imu.run.run.outputs)
    with_gyro, without = tmp_path / "imu.csv", tmp_path / "accel.csv"
    write_gyro_run(with_gyro, imu.run)
    write_run(without, accel_only.run)
    a, b = (calibrate_dynamic(read_run(path)) for path in (with_gyro, without))
    for name, value in a.flat().items():
        if value is None:
            assert b.flat()[name] is None
        else:
            assert b.flat()[name] == pytest.approx(value, rel=1e-12, abs=1e-12), name
    assert a.flat_sigma() == pytest.approx(b.flat_sigma(), rel=1e-12, abs=1e-12)


def test_the_shared_frame_reads_the_filters_units():
    frame = SharedFrame.from_values({"offset_ms": 8.0, "drift_ppm": -60.0, "delta_lambda2": 3.0, "dR_x": 1.0},
                                    {"offset_ms": 0.2, "drift_ppm": 2.0}, (15.0, 9.0, 5.0))
    assert frame.offset_s == pytest.approx(8e-3) and frame.drift == pytest.approx(-60e-6)
    assert frame.lever_arm_m == pytest.approx((0.016, 0.009, 0.005))
    assert frame.lag_s(np.array([110.0]))[0] == pytest.approx(8e-3 + 60e-6 * 110)
    assert frame.sigma == pytest.approx({"offset_s": 2e-4, "drift": 2e-6, "dlambda2": 0.0})
