"""A multi-module session on the simulated devices (Qt-free): the fixture's modules on the
virtual stand the connected sim devices describe, written as a session folder (with each
module's truth) and calibrated as an opened session folder is.

The several-module acquisition runs on the simulator only: no device plugin serves several
modules yet, so with real devices a fixture is refused (SESSION_ON_SIMULATOR_ONLY says so).
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.simulate import write_simulated_session
from triadcal.estimator.simulate import with_overrides
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.sim.devices import MODULE_SETTINGS, rig_config

from .job_listener import JobListener
from .multi_module import CalibratedSession, calibrate_session_folder

SIMULATED_DEVICE = "sim"
SESSION_ON_SIMULATOR_ONLY = ("a fixture's several modules are acquired on the simulated devices only "
                             "(real multi-module acquisition is not built yet)")


def simulate_fixture_session(fixture_path: Path, module_settings: Mapping[str, Any], law: HarmonicLaw,
                             folder: Path, listener: JobListener) -> CalibratedSession:
    """The fixture's modules through `law` on the sim devices' virtual stand (their preset, seed and
    rates), written in `folder` (the runs, session.json, truth/), then calibrated (dynamic, joint)."""
    fixture = Fixture.load(fixture_path)
    settings = MODULE_SETTINGS.resolve(module_settings)
    rng = np.random.default_rng(settings["seed"])
    base = with_overrides(rig_config(settings, rng), trajectory=law)
    listener.on_message(f"{SESSION_ON_SIMULATOR_ONLY}: simulating {len(fixture)} modules of {fixture_path.name} "
                        f"for {law.duration_s:.0f} s at {base.sample_rate_hz:g} Hz")
    write_simulated_session(folder, base, fixture, rng, what="session")
    listener.on_message(f"session written in {folder}; calibrating every module (dynamic, the stand's errors joint)")
    return calibrate_session_folder(folder, start_method="spawn")
