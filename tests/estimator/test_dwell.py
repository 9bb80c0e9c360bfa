"""Dwell detection against the plan the simulator followed."""
import numpy as np
import pytest

from triadcal.estimator.dwell import (
    CalibrationInputError,
    MovingVariance,
    dwell_statistics,
    dwells_from_angles,
    find_dwells,
    require_positions,
)
from triadcal.estimator.runfile import RunData
from triadcal.estimator.scalar import calibrate_scalar
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import FunctionMotion, StaticPlan


@pytest.fixture(scope="module")
def sim():
    rng = np.random.default_rng(11)
    return simulate(with_overrides(preset("static-12", rng), angle_noise_arcsec=3.0, angle_quantum_arcsec=1.0), rng)


def inside_plan(dwells, plan, margin_s, creep_s):
    """Each dwell lies in its own planned dwell, reaching at most creep_s into the moves before and
    after it (a quintic move creeps at both ends), and covers all but margin_s of it."""
    planned = plan.dwell_intervals()
    assert len(dwells) == len(planned)
    for d, (start, end) in zip(dwells, planned):
        assert start - creep_s <= d.start_s and d.start_s + d.length_s <= end + creep_s
        assert d.length_s >= (end - start) - margin_s


def test_angle_readings_give_the_planned_dwells_after_settling(sim):
    dwells = find_dwells(sim.run, settle_s=1.0)
    inside_plan(dwells, sim.config.trajectory, margin_s=2.0, creep_s=0.3)
    planned_starts = np.array([s for s, _ in sim.config.trajectory.dwell_intervals()])
    # every dwell after a move starts one settling time late; the first has nothing to settle from
    assert np.allclose(np.array([d.start_s for d in dwells])[1:] - planned_starts[1:], 1.0, atol=0.35)
    assert dwells[0].start == 0


def test_moving_variance_alone_finds_the_same_positions(sim):
    free = RunData(sim.run.t, None, sim.run.outputs, sim.run.meta)
    dwells = find_dwells(free, threshold_multiplier=6.0, trim_s=1.0)
    inside_plan(dwells, sim.config.trajectory, margin_s=3.0, creep_s=0.3)
    # untrimmed (as imu_tk), the variance stays under the threshold for up to a second of a smooth move
    untrimmed = find_dwells(free, threshold_multiplier=6.0, trim_s=0.0)
    inside_plan(untrimmed, sim.config.trajectory, margin_s=1.0, creep_s=1.4)


def test_moving_variance_threshold_base_is_the_initial_variance_norm():
    rng = np.random.default_rng(0)
    t = np.arange(3000) / 100.0
    w = rng.normal(0.0, [1.0, 2.0, 3.0], (3000, 3))
    w[1500:1600] += np.linspace(0, 500, 100)[:, None]  # a move
    mv = MovingVariance(t, w, init_still_s=10.0, window_samples=51)
    # imu_tk's initial interval runs up to and including the first sample at t0 + 10 s: 0..1000
    expected = np.linalg.norm(w[:1001].var(axis=0, ddof=1))
    assert mv.base == pytest.approx(expected)
    dwells = mv.dwells(4.0, min_samples=50)
    assert len(dwells) == 2 and dwells[0].stop <= 1500 and dwells[1].start >= 1600


def test_a_slow_drift_is_not_a_dwell():
    t = np.arange(0, 60, 0.01)
    creeping = np.column_stack([np.radians(0.002) * t, np.zeros_like(t)])  # 0.12 deg over a minute
    assert dwells_from_angles(t, creeping, tolerance_deg=0.01, min_dwell_s=5.0) == []


def test_statistics_of_the_first_samples_only(sim):
    dwells = find_dwells(sim.run)
    full, first = dwell_statistics(sim.run.outputs, dwells), dwell_statistics(sim.run.outputs, dwells, 100)
    assert (first.count == 100).all() and first.samples == 100 * len(dwells)
    d = dwells[3]
    assert np.allclose(first.mean[3], sim.run.outputs[d.start:d.start + 100].mean(axis=0))
    assert np.allclose(full.mean_cov[3], np.cov(sim.run.outputs[d.start:d.stop].T) / d.samples)


def test_too_few_positions_names_found_and_needed():
    plan = StaticPlan.standard(6, dwell_s=10.0)
    rng = np.random.default_rng(1)
    run = simulate(with_overrides(preset("static-12", rng), trajectory=plan), rng).run
    dwells = find_dwells(run)
    assert len(dwells) == 6
    needs_ten = r"found 6 dwell position\(s\); the scalar method needs at least 10"
    with pytest.raises(CalibrationInputError, match=needs_ten):
        require_positions(dwells, 10, "scalar")


def test_no_still_start_and_unknown_detector_are_refused(sim):
    with pytest.raises(CalibrationInputError, match="initial still period"):
        MovingVariance(sim.run.t, sim.run.outputs, init_still_s=0.0)
    with pytest.raises(CalibrationInputError, match="unknown dwell detector"):
        find_dwells(sim.run, detector="magic")
    with pytest.raises(CalibrationInputError, match="no angle readings"):
        find_dwells(RunData(sim.run.t, None, sim.run.outputs, sim.run.meta), detector="angles")


def test_free_hand_still_periods_of_a_second_and_a_half_are_found_with_the_defaults():
    """Hand-held six-side data: 30 s still, then 12 orientations held 1.5 s each, no angle readings.
    The signal detector's defaults (0.5 s, trim at most a fifth) find every one, as imu_tk's do;
    the former 5 s minimum found none of them."""
    plan = StaticPlan.standard(12, dwell_s=1.5, move_s=1.5)

    def hand(t):
        angles = plan.evaluate(np.clip(np.asarray(t, float) - 30.0, 0.0, None)).angle
        return angles[:, 0], angles[:, 1]

    rng = np.random.default_rng(3)
    config = with_overrides(preset("static-12", rng), trajectory=FunctionMotion(hand, 30.0 + plan.duration_s),
                            sample_rate_hz=100.0)
    sim = simulate(config, rng)
    free = RunData(sim.run.t, None, sim.run.outputs, sim.run.meta)
    result = calibrate_scalar(free)
    assert len(result.extra["dwells"]) == 12   # the first orientation is held from the start
    with pytest.raises(CalibrationInputError, match="found 1 dwell position"):
        calibrate_scalar(free, min_dwell_s=5.0)   # the initial still period alone
    for name in ("K_x", "K_y", "K_z", "W0_x", "W0_y", "W0_z"):
        assert abs(result.flat()[name] - sim.truth.flat()[name]) < 4 * result.flat_sigma()[name], name
