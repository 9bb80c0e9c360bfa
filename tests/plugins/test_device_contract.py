"""The interface contract, for every built-in device of this page that needs no hardware."""
from __future__ import annotations

import numpy as np
import pytest

from triadcal.estimator.runfile import LevelCheck, write_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.api import (AccelerometerModule, AngleBlock, DeviceContext, LevelInput, ManualClock, OutputBlock,
                         Stand, StandLimits, StandStatus)
from triadcal.plugins.level_manual import plugin as level_manual
from triadcal.plugins.manager import load_plugins
from triadcal.plugins.replay import plugin as replay
from triadcal.plugins.sim import plugin as sim

KINDS = [("stand", "sim"), ("module", "sim"), ("level", "sim"), ("stand", "replay"), ("module", "replay"),
         ("level", "replay"), ("level", "manual")]
INTERFACE = {"stand": Stand, "module": AccelerometerModule, "level": LevelInput}


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    rng = np.random.default_rng(0)
    config = with_overrides(preset("table4-exp1", rng), trajectory=HarmonicLaw(still_s=1.0, oscillation_s=2.0))
    path = tmp_path_factory.mktemp("contract") / "run.csv"
    write_run(path, simulate(config, rng).run)
    return path


@pytest.fixture(scope="module")
def registry():
    return load_plugins(discover=False, extra={"sim": sim, "replay": replay, "level_manual": level_manual}).registry


def test_this_page_covers_every_device_of_these_plugins(registry):
    assert sorted(KINDS) == sorted((k.kind, k.name) for k in registry.all())


@pytest.mark.parametrize("kind,name", KINDS)
def test_device_honours_the_interface(registry, run_file, kind, name):
    context = DeviceContext(clock=ManualClock(), instant=True)
    settings = {"path": str(run_file)} if name == "replay" else {}
    device = registry.get(kind, name).create(context, **settings)
    assert isinstance(device, INTERFACE[kind])
    assert device.info.kind == kind and device.info.plugin == registry.get(kind, name).plugin
    if kind == "level":
        reading = device.read_level()
        assert isinstance(reading, LevelCheck) and reading.sigma_arcmin > 0
        return
    device.open()
    if kind == "stand":
        assert isinstance(device.limits, StandLimits) and isinstance(device.status(), StandStatus)
        device.stop()  # safe at any time
        device.run_profile(device.recorded_profile() if name == "replay" else HarmonicLaw(1.0, 30.0, 1.0, 12.0,
                                                                                           1.0, 2.0, 1.0))
        blocks = [device.read_angles() for _ in range(20)]
        assert all(isinstance(b, AngleBlock) and b.angles_rad.shape == (len(b.t_s), 2) for b in blocks)
        device.stop()
        device.stop()
    else:
        assert device.sample_rate_hz > 0 and device.unit in ("mV", "counts")
        device.start()
        if name == "replay":
            registry.get("stand", "replay").create(context, **settings).run_profile(None)
        blocks = [device.read_outputs() for _ in range(20)]
        assert all(isinstance(b, OutputBlock) and b.outputs.shape == (len(b.t_s), 3) for b in blocks)
        device.stop()
    t = np.concatenate([b.t_s for b in blocks])
    assert len(t) > 0 and np.all(np.diff(t) > 0) and t[-1] <= context.clock.now()
    device.close()
