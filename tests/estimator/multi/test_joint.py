"""Done when: a 4-module simulated session calibrates every module within 3 sigma of its truth,
with the stand's errors estimated once from all of them at the joint bound (about 1/sqrt(N))."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.estimator.dynamic.layout import PARAMETERS
from triadcal.estimator.multi.bound import session_bounds
from triadcal.estimator.multi.joint import FEED_INTERVAL_S, LIVE_STEP_HZ, SessionCalibrator, calibrate_session
from triadcal.estimator.multi.session import read_session, write_session
from triadcal.estimator.multi.simulate import evenly, module_configs, simulate_session
from triadcal.estimator.simulate import preset, with_overrides

STAND = ("delta_psi", "delta_theta_c", "delta_lambda2")


def _short_law(seed=0):
    """100 Hz, 2 s still + 20 s of the seed's law: short for CI, every parameter observable."""
    config = preset("table4-exp1", np.random.default_rng(seed))
    return replace(with_overrides(config, sample_rate_hz=100.0),
                   trajectory=replace(config.trajectory, still_s=2.0, oscillation_s=20.0, ramp_s=5.0))


@pytest.fixture(scope="module")
def four_modules(tmp_path_factory):
    base = _short_law()
    sim = simulate_session(base, evenly(base, 4), np.random.default_rng(21))
    folder = tmp_path_factory.mktemp("session")
    write_session(folder, sim.runs)
    return sim, calibrate_session(read_session(folder), processes=2)


def _errors_in_sigma(result, truth):
    values, sigma, true = result.flat(), result.flat_sigma(), truth.flat()
    return {k: (values[k] - true[k]) / sigma[k] for k in values if values[k] is not None and k in true}


def test_every_module_within_3_sigma_of_its_truth(four_modules):
    sim, joint = four_modules
    assert list(joint.modules) == ["SN-1", "SN-2", "SN-3", "SN-4"]
    pooled = []
    for serial, result in joint.modules.items():
        z = _errors_in_sigma(result, sim.truths[serial])
        assert set(PARAMETERS) <= set(z)
        assert max(abs(v) for v in z.values()) < 3.0, (serial, z)
        pooled += list(z.values())
        # Every module reports the one fused stand.
        assert result.values.stand == pytest.approx(joint.stand.values)
    assert 0.6 < np.sqrt(np.mean(np.square(pooled))) < 1.4   # honest sigmas, 72 normalised errors


def test_fused_stand_agrees_with_the_truth_and_the_joint_bound(four_modules):
    sim, joint = four_modules
    truth = sim.truths["SN-1"].values.stand
    bounds = session_bounds(list(sim.configs.values()))
    for name in STAND:
        key = f"{name}_arcmin"
        assert abs(joint.stand.values[key] - truth[key]) < 3 * joint.stand.sigma[key]
        # The filters' prior adds a little information on a 22 s run: sigma a few % under the bound.
        assert 0.85 < joint.stand.sigma[key] / bounds[0].sigma[name] < 1.05
    for (serial, result), bound in zip(joint.modules.items(), bounds):
        ratios = {n: result.flat_sigma()[n] / bound.sigma[n] for n in PARAMETERS}
        assert 0.8 < min(ratios.values()) and max(ratios.values()) < 1.05, (serial, ratios)
        # The clocks' offset and drift: their prior weighs more on so short a run.
        assert all(0.6 < result.flat_sigma()[n] / bound.sigma[n] < 1.05 for n in bound.names), serial


def test_stand_sigma_shrinks_as_one_over_root_n(four_modules):
    """dpsi and dtheta_c: half of one module's; dlambda2 less, since only the level reading
    separates it from every module's gamma_y, gamma_z."""
    _, joint = four_modules
    for name in STAND:
        key = f"{name}_arcmin"
        alone = np.mean([a.flat_sigma()[name] for a in joint.alone.values()])
        ratio = joint.stand.sigma[key] / alone
        if name == "delta_lambda2":
            assert 0.5 < ratio < 0.8
        else:
            assert ratio == pytest.approx(0.5, abs=0.05)


def test_the_bound_of_the_stand_shrinks_as_one_over_root_n():
    base = _short_law()
    single = session_bounds([base])[0].sigma
    for n in (2, 4, 8):
        configs = module_configs(base, evenly(base, n), np.random.default_rng(n))
        shared = session_bounds(list(configs.values()))[0].sigma
        for name in ("delta_psi", "delta_theta_c"):
            assert shared[name] * np.sqrt(n) == pytest.approx(single[name], rel=0.1)
        assert shared["delta_lambda2"] < single["delta_lambda2"]
        assert shared["dR_x"] == pytest.approx(single["dR_x"], rel=0.3)   # a module's own: not shared


def test_live_session_fuses_the_modules_live_filters(four_modules):
    sim, _ = four_modules
    two = {s: sim.runs[s] for s in ("SN-1", "SN-2")}
    live = SessionCalibrator({s: r.meta for s, r in two.items()})
    run = two["SN-1"]
    for start in range(0, run.samples, 500):
        stop = start + 500
        snap = live.update(run.t[start:stop], run.angles_rad[start:stop],
                           {s: r.outputs[start:stop] for s, r in two.items()})
    assert snap is not None
    truth = sim.truths["SN-1"].values.stand
    alone = [c.snapshot().sigma for c in live.calibrators.values()]
    for name in STAND:
        key = f"{name}_arcmin"
        assert abs(snap.stand.values[key] - truth[key]) < 3 * snap.stand.sigma[key]
        assert snap.stand.sigma[key] < min(a[name] for a in alone)
        for serial in two:
            assert snap.modules[serial][name] == pytest.approx(snap.stand.values[key])


def test_the_live_session_feeds_small_chunks_together_and_gives_what_one_chunk_gives(four_modules):
    """A device's 10 ms chunks are fed to the filters every FEED_INTERVAL_S; the estimates do not
    depend on the chunking, so the steps are the ones the filters make of the data whole."""
    sim, _ = four_modules
    two = {s: sim.runs[s] for s in ("SN-1", "SN-2")}
    run = two["SN-1"]
    whole = SessionCalibrator({s: r.meta for s, r in two.items()})
    whole.update(run.t, run.angles_rad, {s: r.outputs for s, r in two.items()})
    chunked = SessionCalibrator({s: r.meta for s, r in two.items()})
    fed_at = []
    for k in range(run.samples):   # one sample (10 ms) a chunk
        if chunked.update(run.t[k:k + 1], run.angles_rad[k:k + 1], {s: r.outputs[k:k + 1] for s, r in two.items()}):
            fed_at.append(run.t[k])
    gaps = np.diff(fed_at)
    assert len(fed_at) > 100 and gaps.min() >= FEED_INTERVAL_S - 1e-9
    for serial in two:
        t_whole, _, values_whole, _ = whole.calibrators[serial].track.arrays()
        t_chunked, _, values_chunked, _ = chunked.calibrators[serial].track.arrays()
        # The chunked filters lack at most the steps of the last feed interval not yet fed.
        assert len(t_whole) - len(t_chunked) <= FEED_INTERVAL_S * LIVE_STEP_HZ + 1
        n = len(t_chunked)
        assert np.array_equal(t_whole[:n], t_chunked) and np.allclose(values_whole[:n], values_chunked, rtol=1e-9,
                                                                        atol=1e-12, equal_nan=True)
