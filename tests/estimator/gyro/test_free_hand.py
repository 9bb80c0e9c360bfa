"""The free-hand gyro calibration (imu_tk's method): its integration, a simulated hand-turned IMU, and
imu_tk's own Xsens recording against imu_tk's results."""
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from triadcal.estimator.dwell import CalibrationInputError, MovingVariance
from triadcal.estimator.gyro.free_hand import (
    IMU_TK_DEMO,
    FreeHandDetection,
    ImuTkGyro,
    calibrate_free_hand,
    fit_gyro,
    imu_tk_frame,
    to_gyro_params,
)
from triadcal.estimator.gyro.integrate import segment_rotations
from triadcal.estimator.gyro.model import GyroParams, gyro_outputs
from triadcal.estimator.model import DEG
from triadcal.estimator.runfile import RunData, RunMeta
from triadcal.estimator.triad_frame import axis_sensitivities, inter_axis_angles_arcmin, parameter_set

PEER = Path(__file__).resolve().parents[3] / ".." / "shared" / "peers" / "imu_tk"
RATE_HZ = 100.0
COUNTS_META = RunMeta(K_nominal_mV_per_g=(4096.0,) * 3, W0_nominal_mV=(32768.0,) * 3, output_unit="counts")


def _imu_tk_sequential(t, omega, first, last):
    """imu_tk's integrateGyroInterval as written: one normalised RK4 step per sample pair."""
    def skew(w):
        x, y, z = w
        return np.array([[0, -x, -y, -z], [x, 0, z, -y], [y, -z, 0, x], [z, y, -x, 0]])
    q = np.array([1.0, 0, 0, 0])
    for i in range(first, last):
        dt, w0, w1 = t[i + 1] - t[i], omega[i], omega[i + 1]
        k1 = 0.5 * skew(w0) @ q
        k2 = 0.5 * skew(0.5 * (w0 + w1)) @ (q + 0.5 * dt * k1)
        k3 = 0.5 * skew(0.5 * (w0 + w1)) @ (q + 0.5 * dt * k2)
        k4 = 0.5 * skew(w1) @ (q + dt * k3)
        q = q + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        q /= np.linalg.norm(q)
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()


def test_segment_rotations_are_imu_tks_stepwise_rk4_and_the_true_rotation():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.009, 0.0104, 600))   # uneven stamps, as the Xsens file's
    omega = np.cumsum(rng.normal(0, 0.3, (600, 3)), axis=0)
    segments = [(0, 599), (10, 11), (200, 457)]
    got = segment_rotations(t, omega, segments)
    for R, (first, last) in zip(got, segments):
        assert np.abs(R - _imu_tk_sequential(t, omega, first, last)).max() < 1e-12
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    steady = segment_rotations(t, np.tile(axis * 2.0, (600, 1)), [(0, 599)])[0]   # 2 rad/s about one axis
    exact = Rotation.from_rotvec(axis * 2.0 * (t[599] - t[0])).as_matrix()
    assert np.abs(steady - exact).max() < 1e-9


def test_imu_tk_parameters_become_the_gyro_model_exactly():
    imu_tk = ImuTkGyro(np.array([0.006, 0.001, 0.05, 0.008, -0.025, -0.003]),
                       np.array([2.09e-4, 2.10e-4, 2.095e-4]), np.array([32777.0, 32460.0, 32512.0]))
    params = to_gyro_params(imu_tk)
    omega_rad_s = np.random.default_rng(1).normal(0, 1, (50, 3))
    counts = gyro_outputs(params, np.degrees(omega_rad_s), np.zeros((50, 3)))
    assert np.abs(imu_tk.rates_rad_s(counts) - omega_rad_s).max() < 1e-12
    assert params.B.tolist() == imu_tk.bias.tolist()


# --- a simulated hand-turned IMU: still poses, random rotations between them ---

ACC_A = np.array([[4100.0, 0, 0], [4096 * 0.004, 4080.0, 0], [-4090 * 0.003, 4090 * 0.006, 4090.0]])  # counts/g
ACC_W0 = np.array([33100.0, 33300.0, 32400.0])
TRUTH = GyroParams([83.4, 83.1, 83.3], [32777.0, 32460.0, 32512.0],
                   {"alpha_x": 25.0, "alpha_y": -20.0, "beta_x": 80.0, "beta_z": 4.0, "gamma_y": -9.0,
                    "gamma_z": 185.0})


def _hand_turned(seed, poses=30, init_s=20.0, still_s=3.0, turn_s=1.5, acc_noise=3.0, gyro_noise=2.0):
    """Acc and gyro counts of an IMU held still, turned by hand about a random axis, held still again.

    A turn of angle theta about the body axis n: body rate n theta'(t), theta' = theta/T (1 - cos(2 pi t/T)).
    """
    rng = np.random.default_rng(seed)
    dt = 1.0 / RATE_HZ
    attitude = Rotation.from_rotvec(rng.normal(0, 1, 3))   # body -> world
    rates, attitudes = [np.zeros((int(init_s * RATE_HZ), 3))], [attitude] * int(init_s * RATE_HZ)
    for _ in range(poses):
        n = rng.normal(0, 1, 3)
        n /= np.linalg.norm(n)
        theta = rng.uniform(60, 150) * DEG
        tau = np.arange(1, int(turn_s * RATE_HZ) + 1) * dt
        angle = theta * (tau / turn_s - np.sin(2 * np.pi * tau / turn_s) / (2 * np.pi))
        rates.append(np.outer(theta / turn_s * (1 - np.cos(2 * np.pi * tau / turn_s)), n))
        attitudes += [attitude * Rotation.from_rotvec(np.outer(angle, n)[k]) for k in range(len(tau))]
        attitude = attitude * Rotation.from_rotvec(theta * n)
        rates.append(np.zeros((int(still_s * RATE_HZ), 3)))
        attitudes += [attitude] * int(still_s * RATE_HZ)
    omega = np.vstack(rates)
    up = np.array([r.inv().apply([0.0, 0.0, 1.0]) for r in attitudes])   # the specific force at rest, g
    t = np.arange(len(omega)) * dt
    acc = up @ ACC_A.T + ACC_W0 + rng.normal(0, acc_noise, up.shape)
    gyro = gyro_outputs(TRUTH, np.degrees(omega), up) + rng.normal(0, gyro_noise, up.shape)
    return RunData(t, None, acc, COUNTS_META), gyro


SIM_DETECTION = FreeHandDetection(init_still_s=20.0, threshold_multiplier=6.0)


def _flat(params):
    return {**{f"Kg_{a}": params.Kg[k] for k, a in enumerate("xyz")},
            **{f"B_{a}": params.B[k] for k, a in enumerate("xyz")}, **params.angles_arcmin}


def test_simulated_free_hand_imu_is_recovered_within_its_sigma():
    """The acc truth is lower-triangular, so the scalar frame is the truth's frame and Mg compares directly.
    The sigmas carry the accelerometer calibration's and the bias's errors: without them RMS(error/sigma) is 1.21."""
    normalised = []
    for seed in range(6):
        acc, gyro = _hand_turned(seed)
        result = calibrate_free_hand(acc, gyro, 4778 * DEG, detection=SIM_DETECTION).gyro
        assert result.transitions == 30
        got, sigma, truth = _flat(result.params), _flat(result.sigma), _flat(TRUTH)
        errors = {k: (got[k] - truth[k]) / sigma[k] for k in truth}
        assert all(abs(e) < 3.5 for e in errors.values()), (seed, errors)
        normalised += list(errors.values())
    assert 0.65 < np.sqrt(np.mean(np.square(normalised))) < 1.15   # 1.21 with the fit's scatter alone


def test_too_few_rotations_and_mismatched_gyro_rows_are_refused():
    acc, gyro = _hand_turned(7, poses=4)
    with pytest.raises(CalibrationInputError, match="found 5 dwell position.*needs at least 10"):
        calibrate_free_hand(acc, gyro, 83.0, detection=FreeHandDetection(init_still_s=20.0))   # swept
    dwells = MovingVariance(acc.t, acc.outputs, 20.0).dwells(6.0, 100)
    with pytest.raises(CalibrationInputError, match="5 still dwells give 4 rotations.*needs at least 5"):
        fit_gyro(acc.t, gyro, 2000, np.tile([0.0, 0.0, 1.0], (5, 1)), dwells, 1e-4)
    with pytest.raises(CalibrationInputError, match="one row per accelerometer sample"):
        calibrate_free_hand(acc, gyro[:-1], 83.0, detection=SIM_DETECTION)
    with pytest.raises(CalibrationInputError, match="use scalar or imu_tk"):
        calibrate_free_hand(acc, gyro, 83.0, detection=SIM_DETECTION, frame="body")
    with pytest.raises(CalibrationInputError, match="nominal scale -83.0 is not a positive number"):
        calibrate_free_hand(acc, gyro, -83.0, detection=SIM_DETECTION)
    broken = gyro.copy()
    broken[1234, 1] = np.nan
    with pytest.raises(CalibrationInputError, match="not finite from sample 1234"):
        calibrate_free_hand(acc, broken, 83.0, detection=SIM_DETECTION)


# --- real data: imu_tk's Xsens recording (../shared/peers/imu_tk, README.md there) ---

IMU_TK_START_KG = 6258 * DEG   # imu_tk's demo starts from K = 1/6258 (rad/s) per count


@pytest.fixture(scope="module")
def xsens():
    if not (PEER / "xsens_gyro.txt").exists():
        pytest.skip(f"peer data not found at {PEER.resolve()} (shared/ must sit beside the repository)")
    acc, gyro = np.loadtxt(PEER / "xsens_acc.txt"), np.loadtxt(PEER / "xsens_gyro.txt")
    run = RunData(acc[:, 0], None, acc[:, 1:], COUNTS_META)
    peer = json.loads((PEER / "peer_results.json").read_text())["gyro"]
    ours = calibrate_free_hand(run, gyro[:, 1:], IMU_TK_START_KG, detection=IMU_TK_DEMO, frame="imu_tk")
    return ours, peer


def _axes(params):
    return parameter_set(params.Kg, params.B, params.angles_arcmin)


def test_xsens_gyro_agrees_with_imu_tk(xsens):
    """Issue 27's target: scale factors within 0.1 %, angles between the axes within 5'."""
    ours, peer = xsens
    gyro = ours.gyro
    assert gyro.transitions == peer["n_residual_blocks"] == 37 and ours.threshold_multiplier == 6
    assert gyro.cost == pytest.approx(peer["final_cost"], rel=1e-3)
    # imu_tk's own scale factors, like for like: the same frame (imu_tk's) and parameterisation
    assert np.abs(gyro.imu_tk.scale / peer["K_rad_s_per_count"] - 1).max() < 1e-3
    assert np.abs(gyro.imu_tk.bias - peer["b_counts"]).max() < 1e-6
    # frame-free: each axis's sensitivity and the angles between the axes
    peer_S = np.linalg.inv(np.array(peer["T"]) * peer["K_rad_s_per_count"]) * DEG
    assert np.abs(axis_sensitivities(_axes(gyro.params)) / np.linalg.norm(peer_S, axis=1) - 1).max() < 1e-3
    angles = inter_axis_angles_arcmin(_axes(gyro.params))
    for pair, peer_angle in peer["axis_angle_deviation_from_90deg_arcmin"].items():
        assert abs(angles[pair] - peer_angle) < 5.0, pair


def test_xsens_gyro_axes_do_not_depend_on_the_accelerometer_frame(xsens):
    """The same fit in the scalar frame: Mg turns with the frame, the axes' lengths and angles stay."""
    ours, _ = xsens
    acc, gyro = np.loadtxt(PEER / "xsens_acc.txt"), np.loadtxt(PEER / "xsens_gyro.txt")
    scalar = calibrate_free_hand(RunData(acc[:, 0], None, acc[:, 1:], COUNTS_META), gyro[:, 1:],
                                 IMU_TK_START_KG, detection=IMU_TK_DEMO).gyro
    a, b = _axes(ours.gyro.params), _axes(scalar.params)
    assert np.abs(axis_sensitivities(a) / axis_sensitivities(b) - 1).max() < 1e-6
    assert all(abs(inter_axis_angles_arcmin(a)[p] - v) < 0.01 for p, v in inter_axis_angles_arcmin(b).items())
    assert abs(ours.gyro.params.angles_arcmin["gamma_z"] - scalar.params.angles_arcmin["gamma_z"]) > 30


def test_imu_tk_frame_is_upper_triangular_and_keeps_the_axes():
    A = ACC_A @ Rotation.from_rotvec([0.02, -0.01, 0.03]).as_matrix().T
    U = imu_tk_frame(A)
    assert np.allclose(np.tril(U, -1), 0, atol=1e-12) and (np.diag(U) > 0).all()
    assert np.allclose(U @ U.T, A @ A.T)
