"""The simulated stand and module: physics against the simulator's truth, limits, pacing."""
from __future__ import annotations

import math

import numpy as np
import pytest

from triadcal.estimator.model import DEG, gravity_in_platter, sensor_output
from triadcal.estimator.trajectory import HarmonicLaw, StaticPlan, peak_rate_and_acceleration
from triadcal.plugins.api import DeviceContext, LimitError, ManualClock, MonotonicClock, StandState
from triadcal.plugins.kinematics import smooth_move
from triadcal.plugins.sim.devices import LEVEL_SETTINGS, MODULE_SETTINGS, STAND_SETTINGS, SimLevel, SimModule, SimStand


def devices(instant=True, stand=None, module=None, **rig):
    context = DeviceContext(clock=ManualClock(), instant=instant)
    s = SimStand({**STAND_SETTINGS.defaults(), **rig, **(stand or {})}, context)
    m = SimModule({**MODULE_SETTINGS.defaults(), **rig, **(module or {})}, context)
    s.open(), m.open(), m.start()
    return context, s, m


def run_until_idle(stand, module):
    angles, outputs, lost = [], [], 0
    while True:
        o, a = module.read_outputs(), stand.read_angles()  # the module's read moves the instant clock
        angles.append(np.column_stack([a.t_s, a.angles_rad]))
        outputs.append(np.column_stack([o.t_s, o.outputs]))
        lost += o.lost
        if stand.status().state == StandState.IDLE:
            return np.vstack(angles), np.vstack(outputs), lost


def test_instant_mode_runs_a_100_s_law_on_the_manual_clock():
    context, stand, module = devices()
    law = HarmonicLaw()
    stand.run_trajectory(law)
    angles, outputs, _ = run_until_idle(stand, module)
    assert law.duration_s <= context.clock.now() < law.duration_s + 0.2
    assert len(outputs) == pytest.approx(1000 * law.duration_s, abs=200)  # 1 kHz, the preset's rate
    assert len(angles) == pytest.approx(100 * law.duration_s, abs=20)  # 100 Hz telemetry
    # Ideal sensors: the readings are the law itself.
    np.testing.assert_allclose(angles[:, 1:], law.evaluate(angles[:, 0]).angle, atol=1e-12)
    assert np.all(np.diff(outputs[:, 0]) > 0)


def test_outputs_at_rest_are_the_truth_model_within_the_noise():
    context, stand, module = devices(preset="static-12", noise_mg=1.0)
    plan = StaticPlan.standard(6, dwell_s=2.0, move_s=4.0)
    stand.move_to(*plan.positions_rad[0])
    run_until_idle(stand, module)
    stand.run_trajectory(plan)
    _, outputs, _ = run_until_idle(stand, module)
    truth = stand.session.config.truth
    K = truth.triad.K
    for (start, end), position in zip(plan.dwell_intervals(), plan.positions_rad):
        t0 = stand._trajectory_start
        inside = (outputs[:, 0] > t0 + start + 0.1) & (outputs[:, 0] < t0 + end - 0.1)
        expected = sensor_output(gravity_in_platter(*position), truth.triad)
        mean = outputs[inside, 1:].mean(axis=0)
        sigma_mean = 1e-3 * K / math.sqrt(inside.sum())  # 1 mg noise per sample
        assert np.all(np.abs(mean - expected) < 5 * sigma_mean)


def test_trajectory_beyond_the_peak_rate_raises_a_clear_limit_error():
    _, stand, _ = devices(stand={"peak_rate_deg_s": 50.0})
    with pytest.raises(LimitError, match=r"peak rate 75\.\d deg/s exceeds the stand's 50\.0 deg/s"):
        stand.run_trajectory(HarmonicLaw())


def test_move_outside_the_angle_range_raises():
    _, stand, _ = devices(stand={"lambda2_range_deg": [-100.0, 100.0]})
    with pytest.raises(LimitError, match=r"lambda2 = 120\.000 deg is outside the stand's range -100\.0\.\.100\.0"):
        stand.move_to(0.0, 120 * DEG)


def test_move_to_respects_the_peak_rate_and_acceleration():
    _, stand, _ = devices(stand={"peak_rate_deg_s": 30.0, "peak_acc_deg_s2": 20.0})
    move = smooth_move((0.0, 0.0), (math.pi, -math.pi / 2), stand.limits)
    rate, acc = peak_rate_and_acceleration(move, rate_hz=1000.0)
    assert rate <= stand.limits.peak_rate_rad_s * 1.001 and acc <= stand.limits.peak_acc_rad_s2 * 1.001
    assert max(rate / stand.limits.peak_rate_rad_s, acc / stand.limits.peak_acc_rad_s2) > 0.99  # no slower than needed


def test_stop_holds_the_stand_where_it_is():
    context, stand, module = devices()
    stand.move_to(math.pi, 0.0)
    for _ in range(10):
        module.read_outputs()  # 1 s into a longer move
    assert stand.status().state == StandState.MOVING
    stand.stop()
    here = stand.status().angles_rad
    assert 0 < here[0] < math.pi
    for _ in range(20):
        module.read_outputs()
    assert stand.status().state == StandState.IDLE and stand.status().angles_rad == here


def test_a_trajectory_must_start_where_the_stand_is():
    _, stand, _ = devices()
    plan = StaticPlan.standard(6, dwell_s=1.0)
    with pytest.raises(Exception, match="move there first"):
        stand.run_trajectory(StaticPlan(plan.positions_rad[1:], 1.0))


def test_real_time_pace_returns_only_samples_whose_time_has_passed():
    context, stand, module = devices(instant=False)
    assert len(module.read_outputs().t_s) == 0  # the clock has not moved
    context.clock.advance(0.5)
    block = module.read_outputs()
    assert len(block.t_s) == 500 and block.t_s[-1] <= context.clock.now()
    assert len(stand.read_angles().t_s) == 50


def test_instant_mode_needs_a_manual_clock():
    with pytest.raises(ValueError, match="ManualClock"):
        SimStand(STAND_SETTINGS.defaults(), DeviceContext(clock=MonotonicClock(), instant=True))


def test_stand_and_module_must_share_one_rig():
    context = DeviceContext(clock=ManualClock(), instant=True)
    SimStand({**STAND_SETTINGS.defaults(), "seed": 1}, context)
    with pytest.raises(ValueError, match="settings differ in seed"):
        SimModule({**MODULE_SETTINGS.defaults(), "seed": 2}, context)


def test_lost_samples_are_counted_in_the_blocks():
    _, stand, module = devices(module={"drop_probability": 0.1}, chunk_s=0.1)
    kept = lost = 0
    for _ in range(100):  # 10 s at 1 kHz
        block = module.read_outputs()
        kept, lost = kept + len(block.t_s), lost + block.lost
    assert kept + lost == 10_000 and 800 < lost < 1200


def test_same_seed_same_data_and_level_reading_from_the_truth():
    runs = []
    for _ in range(2):
        context, stand, module = devices(level_sigma_arcsec=0.001, stand_arcmin=[3.0, -2.0, 1.0, 5.0])
        level = SimLevel(LEVEL_SETTINGS.resolve({"level_sigma_arcsec": 0.001, "stand_arcmin": [3.0, -2.0, 1.0, 5.0]}),
                         context)
        runs.append((module.read_outputs().outputs, level.read_level()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1].delta_psi_minus_delta_lambda2_arcmin == pytest.approx(3.0 - 5.0, abs=1e-3)


def test_no_seed_draws_from_the_contexts_generator():
    def first_outputs(seed):
        context = DeviceContext(clock=ManualClock(), rng=np.random.default_rng(seed), instant=True)
        module = SimModule({**MODULE_SETTINGS.defaults(), "seed": None, "preset": "random-dynamic"}, context)
        module.open(), module.start()
        return module.session.config.truth.triad.K, module.read_outputs().outputs

    (K1, w1), (K2, w2), (K3, _) = first_outputs(1), first_outputs(1), first_outputs(2)
    np.testing.assert_array_equal(w1, w2)
    assert np.all(K1 == K2) and not np.any(K1 == K3)
