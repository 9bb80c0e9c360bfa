"""The static method live: an estimate after every completed position, the same as the final one at the end."""
import numpy as np
import pytest

from triadcal.app.session.live_static import LiveStatic
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.static import MIN_POSITIONS, calibrate_static
from triadcal.estimator.trajectory import StaticPlan


@pytest.fixture(scope="module")
def static_run():
    rng = np.random.default_rng(7)
    plan = StaticPlan.standard(12, dwell_s=8.0, move_s=4.0)
    config = with_overrides(preset("static-12", rng), trajectory=plan, sample_rate_hz=100.0)
    return plan, simulate(config, rng)


def test_a_snapshot_per_completed_position_until_the_final_estimate(static_run):
    plan, sim = static_run
    run = sim.run
    live = LiveStatic(plan, run.meta)
    snapshots = []
    for start in range(0, run.samples, 37):  # chunks as the runner hands them on
        part = slice(start, start + 37)
        snapshot = live.update(run.t[part], run.angles_rad[part], run.outputs[part])
        if snapshot is not None:
            snapshots.append(snapshot)
    ends = [end for _, end in plan.dwell_intervals()]
    assert [s.positions for s in snapshots] == list(range(1, 13))
    assert [s.t_s for s in snapshots] == ends  # at the time each position completed
    # Before the sixth position, what the positions so far determine: nothing after +x alone
    # (said, not guessed), K_x and the biases of y and z once -x is seen, and so on.
    assert not snapshots[0].determined and snapshots[0].values == {} and snapshots[0].not_yet
    assert set(snapshots[1].values) == {"K_x", "W0_y", "W0_z"}
    assert len(snapshots[4].values) == 9 and "K_z" not in snapshots[4].values
    truth = sim.truth.flat()
    for s in snapshots[1:MIN_POSITIONS - 1]:
        assert all(abs(v - truth[name]) < 5 * s.sigma[name] for name, v in s.values.items()), s.positions
    assert all(s.determined for s in snapshots[1:])
    # The last one is the final estimate (the same method on the same dwells), and it meets the truth.
    final = calibrate_static(run).flat()
    last, sigma = snapshots[-1].values, snapshots[-1].sigma
    for name in ("K_x", "W0_y", "alpha_x", "gamma_z"):
        assert last[name] == pytest.approx(final[name], rel=1e-9, abs=1e-9), name
        assert abs(last[name] - truth[name]) < 5 * sigma[name], name
    # More positions, smaller sigmas.
    assert sigma["K_x"] < snapshots[1].sigma["K_x"]
