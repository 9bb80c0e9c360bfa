"""The physics of METHOD.md sections 2-4, checked against physics, not against itself."""
import numpy as np
import pytest

from triadcal.estimator.model import (
    ARCMIN,
    DEG,
    G_STANDARD,
    StandErrors,
    TriadParams,
    c_h2,
    gravity_in_platter,
    kinematic_acceleration,
    misalignment_matrix,
    platter_acceleration,
    platter_rate,
    rot_x,
    rot_y,
    rot_z,
    sensor_output,
    specific_force,
)
from triadcal.estimator.nominal import DEFAULT_NOMINAL
from triadcal.estimator.simulate import SimulationConfig, Truth, VirtualRig
from triadcal.estimator.trajectory import HarmonicLaw

R = np.array([0.133, 0.025, 0.036])


@pytest.mark.parametrize("rot", [rot_x, rot_y, rot_z])
def test_elementary_rotations_are_proper_and_vectorised(rot):
    angles = np.linspace(-4, 4, 17)
    m = rot(angles)
    assert m.shape == (17, 3, 3)
    np.testing.assert_allclose(m @ np.swapaxes(m, 1, 2), np.broadcast_to(np.eye(3), m.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(m), 1.0)
    np.testing.assert_allclose(rot(angles[3]), m[3])


def test_rotation_sense_follows_the_right_hand_rule():
    # Rz(90 deg) maps the rotated frame's x axis onto the parent's y axis, and so on.
    np.testing.assert_allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)


def test_x_axis_reads_plus_one_g_at_rest_with_zero_angles_and_errors():
    f = specific_force(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, R)
    np.testing.assert_allclose(f, [1.0, 0.0, 0.0], atol=1e-15)


def test_at_rest_the_specific_force_is_one_g_in_every_orientation():
    rng = np.random.default_rng(1)
    n = 500
    l1, l2 = rng.uniform(-np.pi, np.pi, (2, n))
    dpsi, dtheta = rng.normal(0, 1 * DEG, 2)
    zero = np.zeros(n)
    f = specific_force(l1, l2, zero, zero, zero, zero, R, dpsi, dtheta)
    np.testing.assert_allclose(np.linalg.norm(f, axis=1), 1.0, atol=1e-13)


def test_level_up_direction_in_the_platter_frame():
    # Level and at rest, up in frame 2 is (cos l1, sin l1 sin l2, sin l1 cos l2).
    l1, l2 = np.array([0.3, 1.2, -2.0]), np.array([0.7, -0.4, 2.9])
    expected = np.stack([np.cos(l1), np.sin(l1) * np.sin(l2), np.sin(l1) * np.cos(l2)], axis=1)
    np.testing.assert_allclose(gravity_in_platter(l1, l2), expected, atol=1e-15)


def test_levelling_error_tilts_gravity_by_the_error_angle():
    f = gravity_in_platter(0.0, 0.0, dpsi=30 * ARCMIN, dtheta=0.0)
    angle = np.arccos(np.clip(f[0], -1, 1))
    assert angle == pytest.approx(30 * ARCMIN, rel=1e-9)


def test_kinematic_acceleration_is_the_second_derivative_of_the_lever_arm_position():
    law = HarmonicLaw(still_s=0.5, oscillation_s=6.0, ramp_s=2.0)
    dt = 1e-4
    t = np.arange(0.0, law.duration_s, dt)
    motion = law.evaluate(t)
    dpsi, dtheta = 40 * ARCMIN, -25 * ARCMIN
    l1, l2 = motion.angle[:, 0] + 0.01, motion.angle[:, 1] - 0.02  # true = reading + offsets
    position_h = c_h2(l1, l2, dpsi, dtheta) @ R
    accel_h = (position_h[2:] - 2 * position_h[1:-1] + position_h[:-2]) / dt**2
    accel_2 = np.einsum("nji,nj->ni", c_h2(l1, l2, dpsi, dtheta)[1:-1], accel_h)
    w = platter_rate(l2, motion.rate[:, 0], motion.rate[:, 1])
    wdot = platter_acceleration(l2, motion.rate[:, 0], motion.rate[:, 1], motion.acc[:, 0], motion.acc[:, 1])
    model = kinematic_acceleration(R, w, wdot)[1:-1]
    assert np.abs(model).max() / G_STANDARD > 0.05  # the test has something to compare
    np.testing.assert_allclose(model / G_STANDARD, accel_2 / G_STANDARD, atol=1e-4)


def test_platter_rate_is_the_rotation_rate_of_c_h2():
    # Skew(w) = C^T dC/dt for the platter's orientation in H.
    law = HarmonicLaw(still_s=0.0, oscillation_s=5.0, ramp_s=1.0)
    t = np.array([1.3, 2.7, 4.1])
    h = 1e-6
    m = law.evaluate(t)
    c_dot = (c_h2(*law.evaluate(t + h).angle.T) - c_h2(*law.evaluate(t - h).angle.T)) / (2 * h)
    skew = np.swapaxes(c_h2(*m.angle.T), 1, 2) @ c_dot
    w = platter_rate(m.angle[:, 1], m.rate[:, 0], m.rate[:, 1])
    np.testing.assert_allclose(np.stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]], axis=1), w, atol=1e-7)


@pytest.mark.parametrize("axis", ["outer", "inner"])
def test_constant_rate_spin_gives_the_centripetal_acceleration(axis):
    rate = np.radians(75.0)
    phase = np.linspace(0, 2 * np.pi, 13)
    zero = np.zeros_like(phase)
    if axis == "outer":  # lambda2 = 0: frame 2's y axis is the spin axis
        w = platter_rate(zero, rate + zero, zero)
        r_perp = np.array([R[0], 0.0, R[2]])
    else:  # spin about the inner axis x
        w = platter_rate(phase, zero, rate + zero)
        r_perp = np.array([0.0, R[1], R[2]])
    a = kinematic_acceleration(R, w, np.zeros_like(w))
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), rate**2 * np.linalg.norm(r_perp), rtol=1e-12)
    np.testing.assert_allclose(a, -(rate**2) * np.broadcast_to(r_perp, a.shape), atol=1e-14)  # towards the axis


def test_dtheta_and_dlambda1_are_interchangeable():
    triad = TriadParams(K=np.array(DEFAULT_NOMINAL.K), W0=np.array(DEFAULT_NOMINAL.W0))
    law = HarmonicLaw(still_s=1.0, oscillation_s=8.0, ramp_s=3.0)
    t = np.linspace(0, law.duration_s, 2001)

    def force(stand):
        rig = VirtualRig(SimulationConfig(Truth(triad, stand), law), np.random.default_rng(0))
        return rig.specific_force(t)

    a = force(StandErrors(dpsi=10 * ARCMIN, dtheta=30 * ARCMIN, dlambda1=-12 * ARCMIN))
    b = force(StandErrors(dpsi=10 * ARCMIN, dtheta=18 * ARCMIN, dlambda1=0.0))
    c = force(StandErrors(dpsi=10 * ARCMIN, dtheta=0.0, dlambda1=18 * ARCMIN))
    np.testing.assert_allclose(a, b, atol=1e-13)
    np.testing.assert_allclose(a, c, atol=1e-13)


def test_sensor_model_with_zero_errors_returns_k_f_plus_w0():
    f = np.random.default_rng(2).normal(0, 1, (50, 3))
    triad = TriadParams(K=[171.5, 175.8, 174.7], W0=[1504.2, 1500.2, 1495.5])
    np.testing.assert_allclose(sensor_output(f, triad), f * triad.K + triad.W0, rtol=1e-14)


def test_sensor_model_misalignment_rows_and_nonlinearity_follow_seed_eq_1():
    angles = {"alpha_x": 0.01, "alpha_y": 0.02, "beta_x": -0.03, "beta_z": 0.04, "gamma_y": 0.05, "gamma_z": -0.06}
    m = misalignment_matrix(angles)
    np.testing.assert_allclose(m, [[1, -0.02, 0.04], [0.01, 1, 0.06], [0.03, 0.05, 1]])
    kij = np.arange(9.0).reshape(3, 3) * 1e-3
    triad = TriadParams(K=[170.0, 172.0, 178.0], W0=[1500.0, 1490.0, 1510.0], nonlinearity=kij)
    triad = triad.with_misalignment(angles)
    f = np.array([0.3, -0.5, 0.8])
    expected = [triad.K[i] * (m[i] @ f + f[i] * sum(kij[i, j] * f[j] for j in range(3))) + triad.W0[i]
                for i in range(3)]
    np.testing.assert_allclose(sensor_output(f, triad), expected, rtol=1e-14)
