import numpy as np
import pytest

from triadcal.estimator.model import gravity_in_platter
from triadcal.estimator.trajectory import (
    FunctionMotion,
    HarmonicLaw,
    StaticPlan,
    angles_for_up_direction,
    peak_rate_and_acceleration,
)


def _numeric_derivative(values, dt):
    return np.gradient(values, dt, axis=0)


def test_harmonic_law_derivatives_are_the_derivatives_of_its_angles():
    law = HarmonicLaw()
    dt = 1e-3
    t = np.arange(0.0, law.duration_s, dt)
    m = law.evaluate(t)
    np.testing.assert_allclose(_numeric_derivative(m.angle, dt)[5:-5], m.rate[5:-5], atol=1e-4)
    np.testing.assert_allclose(_numeric_derivative(m.rate, dt)[5:-5], m.acc[5:-5], atol=1e-4)


def test_harmonic_law_starts_smoothly_from_rest():
    law = HarmonicLaw()
    around = law.evaluate(np.array([law.still_s - 1e-3, law.still_s + 1e-3]))
    assert np.abs(around.rate).max() < 1e-6
    assert np.abs(around.acc).max() < 1e-3
    still = law.evaluate(np.linspace(0, law.still_s, 100))
    assert not still.angle.any() and not still.rate.any()


def test_seed_law_peak_rate_is_75_deg_per_s():
    rate, acc = peak_rate_and_acceleration(HarmonicLaw())
    assert np.degrees(rate) == pytest.approx(360 * 2 * np.pi / 30, rel=2e-3)  # A1 * 2 pi / T1
    assert np.degrees(rate) < 76


@pytest.mark.parametrize("n", [6, 12, 24])
def test_static_plans_take_every_axis_through_plus_minus_g_and_zero(n):
    plan = StaticPlan.standard(n, dwell_s=10.0, move_s=4.0)
    assert len(plan.positions_rad) == n
    mids = np.array([(a + b) / 2 for a, b in plan.dwell_intervals()])
    m = plan.evaluate(mids)
    assert np.abs(m.rate).max() == 0.0
    up = gravity_in_platter(m.angle[:, 0], m.angle[:, 1])
    for axis in range(3):
        assert up[:, axis].max() == pytest.approx(1.0, abs=1e-12)
        assert up[:, axis].min() == pytest.approx(-1.0, abs=1e-12)
        assert np.isclose(up[:, axis], 0.0, atol=1e-12).any()
    assert len({tuple(np.round(u, 9)) for u in up}) == n  # all positions distinct


def test_static_plan_moves_are_smooth():
    plan = StaticPlan.standard(12, dwell_s=5.0, move_s=3.0)
    dt = 1e-3
    t = np.arange(0.0, plan.duration_s, dt)
    m = plan.evaluate(t)
    assert np.abs(np.diff(m.rate, axis=0)).max() < 1e-2  # no jumps in rate
    np.testing.assert_allclose(_numeric_derivative(m.angle, dt)[5:-5], m.rate[5:-5], atol=2e-3)


def test_angles_for_up_direction_put_that_direction_vertical():
    rng = np.random.default_rng(4)
    for up in rng.normal(size=(20, 3)):
        l1, l2 = angles_for_up_direction(up)
        np.testing.assert_allclose(gravity_in_platter(l1, l2), up / np.linalg.norm(up), atol=1e-12)


def test_function_motion_differentiates_a_user_law():
    motion = FunctionMotion(lambda t: (0.5 * np.sin(t), 0.2 * t**2), duration_s=5.0)
    m = motion.evaluate(np.array([1.0, 2.0]))
    np.testing.assert_allclose(m.rate[:, 0], 0.5 * np.cos([1.0, 2.0]), atol=1e-6)
    np.testing.assert_allclose(m.acc[:, 1], 0.4, atol=1e-4)
