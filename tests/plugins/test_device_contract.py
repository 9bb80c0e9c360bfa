"""The conformance kit (triadcal.plugins.testing) run on every built-in device of the sim,
replay and level_manual plugins: the kit's checks against devices whose truth is known."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.estimator.runfile import write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import DeviceContext, ManualClock
from triadcal.plugins.level_manual import plugin as level_manual
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.replay import plugin as replay
from triadcal.plugins.sim import plugin as sim
from triadcal.plugins.testing import Connection, LevelConformance, ModuleConformance, StandConformance


def instant() -> DeviceContext:
    return DeviceContext(clock=ManualClock(), instant=True)


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    rng = np.random.default_rng(0)
    config = with_overrides(preset("table4-exp1", rng), trajectory=HarmonicLaw(still_s=1.0, oscillation_s=2.0))
    path = tmp_path_factory.mktemp("contract") / "run.csv"
    write_run(path, simulate(config, rng).run)
    return path


class Instant:
    clock_tolerance_s = 0.05  # stamped on the context clock itself, the latest within a period of now


class Sim:
    plugin_name, plugin, device_name = "sim", sim, "sim"


class TestSimStand(Sim, Instant, StandConformance):
    stop_within_s = 0.0  # the simulated servo brakes at once

    @pytest.fixture
    def connection(self):
        context = instant()
        return Connection(self.create(context), context)


class TestSimModule(Sim, Instant, ModuleConformance):
    @pytest.fixture
    def connection(self):
        context = instant()
        module = self.create(context)
        # The simulated link drops at the first read disconnect_at_s after start(): from now on.
        return Connection(module, context, drop_link=lambda: setattr(module, "disconnect_at_s", 0.0))


class TestSimLevel(Sim, LevelConformance):
    @pytest.fixture
    def connection(self):
        context = instant()
        return Connection(self.create(context), context)


class Replay:
    plugin_name, plugin, device_name = "replay", replay, "replay"


class TestReplayStand(Replay, Instant, StandConformance):
    stop_within_s = 0.0

    def trajectory_for(self, stand):
        return stand.recorded_trajectory()

    @pytest.fixture
    def connection(self, run_file):
        context = instant()
        return Connection(self.create(context, path=str(run_file)), context)


class TestReplayModule(Replay, Instant, ModuleConformance):
    @pytest.fixture
    def connection(self, run_file):
        context = instant()
        stand = registry().get("stand", "replay").create(context, path=str(run_file))
        return Connection(self.create(context, path=str(run_file)), context,
                          after_start=lambda: stand.run_trajectory(stand.recorded_trajectory()))


class TestReplayLevel(Replay, LevelConformance):
    @pytest.fixture
    def connection(self, run_file):
        context = instant()
        return Connection(self.create(context, path=str(run_file)), context)


class TestManualLevel(LevelConformance):
    plugin_name, plugin, device_name = "level_manual", level_manual, "manual"

    @pytest.fixture
    def connection(self):
        context = instant()
        return Connection(self.create(context, value_arcmin=-1.5), context)


def registry():
    return load_plugins(discover=False, extra={"sim": sim, "replay": replay, "level_manual": level_manual}).registry


def test_this_page_runs_the_kit_on_every_device_of_these_plugins():
    suites = [TestSimStand, TestSimModule, TestSimLevel, TestReplayStand, TestReplayModule, TestReplayLevel,
              TestManualLevel]
    assert sorted((s.kind, s.device_name) for s in suites) == sorted((k.kind, k.name) for k in registry().all())
