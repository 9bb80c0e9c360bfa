"""The replay plugin plays a run file back as if live; the manual level entry validates its form."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.runfile import RunData, RunFileError, write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import DeviceContext, DeviceError, ManualClock, SettingsError, StandState
from triadcal.plugins.level_manual import plugin as level_plugin
from triadcal.plugins.level_manual.form import parse_level_entry, prompt_level
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.replay import plugin as replay_plugin


@pytest.fixture(scope="module")
def registry():
    return load_plugins(discover=False, extra={"replay": replay_plugin, "level_manual": level_plugin}).registry


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    rng = np.random.default_rng(3)
    config = with_overrides(preset("table4-exp1", rng), trajectory=HarmonicLaw(still_s=2.0, oscillation_s=8.0),
                            sample_rate_hz=200.0)
    path = tmp_path_factory.mktemp("replay") / "run.csv"
    write_run(path, simulate(config, rng).run)
    return path


def replay(registry, path, instant=True):
    context = DeviceContext(clock=ManualClock(), instant=instant)
    stand = registry.get("stand", "replay").create(context, path=str(path))
    module = registry.get("module", "replay").create(context, path=str(path))
    return context, stand, module


def test_a_replayed_run_comes_out_of_the_runner_as_it_was_recorded(registry, run_file):
    from triadcal.estimator.runfile import read_run
    original = read_run(run_file)
    context, stand, module = replay(registry, run_file)
    chunks = []
    level = registry.get("level", "replay").create(context, path=str(run_file))
    runner = ProcedureRunner(stand, module, stand.recorded_trajectory(), clock=context.clock, level=level)
    runner.subscribe(chunks.append)
    outcome = runner.run()
    assert outcome.complete, outcome.message
    t = np.concatenate([c.t_s for c in chunks])
    np.testing.assert_allclose(t, original.t - original.t[0], atol=1e-9)
    np.testing.assert_allclose(np.vstack([c.angles_rad for c in chunks]), original.angles_rad, atol=1e-12)
    np.testing.assert_array_equal(np.vstack([c.outputs for c in chunks]), original.outputs)
    assert level.read_level() == original.meta.level_check


def test_real_pace_replays_only_what_is_due(registry, run_file):
    context, stand, module = replay(registry, run_file, instant=False)
    module.start()
    stand.run_trajectory(stand.recorded_trajectory())
    assert stand.status().state == StandState.RUNNING
    context.clock.advance(1.0)
    block = module.read_outputs()
    assert len(block.t_s) == 201 and block.t_s[-1] == pytest.approx(context.clock.now())  # t = 0 .. 1 s
    context.clock.advance(20.0)
    assert stand.status().state == StandState.IDLE
    with pytest.raises(DeviceError, match="played already"):
        stand.run_trajectory(stand.recorded_trajectory())


def test_replay_needs_a_stand_run(registry, tmp_path, run_file):
    from triadcal.estimator.runfile import read_run
    run = read_run(run_file)
    write_run(tmp_path / "free.csv", RunData(run.t, None, run.outputs, run.meta))
    with pytest.raises(ValueError, match="free.csv has no angle readings"):
        replay(registry, tmp_path / "free.csv")
    with pytest.raises(RunFileError, match="nothing"):
        replay(registry, tmp_path / "nothing.csv")
    with pytest.raises(ValueError, match="setting 'path' must name a run file"):
        replay(registry, "")


def test_manual_level_device_returns_the_entered_reading(registry):
    level = registry.get("level", "manual").create(DeviceContext(), value_arcmin=-1.5, sigma_arcmin=0.25)
    assert level.read_level() == LevelCheck(-1.5, 0.25)
    with pytest.raises(SettingsError, match=r"level 'manual': setting 'sigma_arcmin' = 0.0: below 0.001; "
                                            r"it takes a number 0.001..600 arcmin"):
        registry.get("level", "manual").create(DeviceContext(), sigma_arcmin=0.0)


def test_level_form_parses_and_names_the_bad_field():
    assert parse_level_entry(" 0,75 ", "0.5") == LevelCheck(0.75, 0.5)  # a decimal comma is accepted
    with pytest.raises(ValueError, match=r"level reading dpsi - dlambda2 \(arcmin\): not a number: 'abc'"):
        parse_level_entry("abc", "0.5")
    with pytest.raises(ValueError, match="beyond"):
        parse_level_entry("900", "0.5")


def test_text_form_asks_again_after_an_error():
    answers = iter(["x", "", "2.5", "1"])
    told = []
    assert prompt_level(ask=lambda prompt: next(answers), tell=told.append) == LevelCheck(2.5, 1.0)
    assert told == ["error: level reading dpsi - dlambda2 (arcmin): not a number: 'x'"]


def test_a_manual_level_with_no_reading_entered_refuses_to_read_one():
    """Unset, it has read nothing: 0.0 would pass for a measured reading."""
    from triadcal.plugins.api import DeviceError
    from triadcal.plugins.level_manual.plugin import ManualLevel

    level = ManualLevel({"value_arcmin": None, "sigma_arcmin": 0.5}, None)
    with pytest.raises(DeviceError, match="no reading entered yet"):
        level.read_level()
    assert ManualLevel({"value_arcmin": 1.5, "sigma_arcmin": 0.25}, None).read_level().sigma_arcmin == 0.25
