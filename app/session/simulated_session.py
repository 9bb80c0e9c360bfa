"""A multi-module session on the simulated devices (Qt-free): the fixture's triads sampled at
once by a simulated module beside the connected stand, through the procedure runner and the
recorder, every triad's filter live; then the recording as a session folder (with each
triad's truth), calibrated as an opened session folder is.

Only the simulated module serves a fixture chosen in the window (its `fixture` setting), so
with other devices a fixture is refused (SESSION_ON_SIMULATOR_ONLY says so); a device that
samples several triads itself is recorded with `triadcal record`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from triadcal.app.recording.reader import read_recording, recording_to_session
from triadcal.app.recording.recorder import Recorder
from triadcal.estimator.dynamic import DynamicOptions, DynamicSnapshot
from triadcal.estimator.multi.joint import SessionCalibrator, SessionSnapshot
from triadcal.estimator.multi.session import check_session_output, write_session
from triadcal.estimator.runfile import RunMeta
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.registry import DeviceRegistry

from .devices import ConnectedDevices
from .job_listener import JobListener
from .jobs import run_trajectory
from .multi_module import CalibratedSession, calibrate_session_folder

SIMULATED_DEVICE = "sim"
SESSION_ON_SIMULATOR_ONLY = ("a fixture chosen here is sampled by the simulated module only "
                             "(a device that samples several triads is recorded with `triadcal record`)")


@dataclass(frozen=True)
class ModuleSnapshots:
    """The live session at one filter step: each triad's estimate (stand rows fused from all)."""

    t_s: float
    modules: dict[str, DynamicSnapshot]


def record_fixture_session(devices: ConnectedDevices, registry: DeviceRegistry, fixture_path: Path,
                           law: HarmonicLaw, meta: RunMeta, folder: Path, listener: JobListener,
                           plugins: dict[str, str]) -> CalibratedSession:
    """The fixture's triads through `law` on the connected simulated stand, recorded in
    folder/recording; the session folder/session (its runs, session.json, truth/) calibrated."""
    choice = devices.choices["module"]
    module = registry.get("module", choice.device).create(devices.context,
                                                          **{**choice.settings, "fixture": str(fixture_path)})
    fixture = module.fixture
    metas = {s: replace(meta, R_nominal_mm=R) for s, R in zip(fixture.serials, fixture.R_nominal_mm)}
    live = SessionCalibrator(metas, DynamicOptions(refine=False))
    recorder = Recorder(folder / "recording", meta=meta, plugins=plugins, fixture=fixture,
                        settings={"method": "dynamic", "fixture": str(fixture_path), "devices": devices.describe()})
    folder.mkdir(parents=True, exist_ok=True)  # the engine's own folder; its session is checked before the run
    session = check_session_output(folder / "session", fixture.serials, what="the session folder")
    columns = fixture.output_slices()

    def on_chunk(chunk) -> None:
        listener.on_samples(chunk.t_s, chunk.angles_rad, chunk.outputs[:, columns[fixture.serials[0]]])
        fused = live.update(chunk.t_s, chunk.angles_rad, {s: chunk.outputs[:, c] for s, c in columns.items()})
        if fused is not None:
            listener.on_estimate(_snapshots(live, fused))

    listener.on_message(f"{SESSION_ON_SIMULATOR_ONLY}: {len(fixture)} triads of {fixture_path.name} "
                        f"for {law.duration_s:.0f} s at {module.sample_rate_hz:g} Hz, each one's filter live")
    module.open()
    try:
        outcome = run_trajectory(devices, module, law, meta.level_check, listener, on_chunk, "session", recorder)
    finally:
        module.close()
    runs = recording_to_session(read_recording(outcome.recording))
    write_session(session, runs)
    for serial, config in module.triad_configs.items():  # the simulator's truth, for the virtual lab
        run = runs[serial]
        config.truth.as_result(run.duration_s, run.samples).save(session / "truth" / f"{serial}.json")
    listener.on_message(f"session written in {session}; calibrating every triad (dynamic, the stand's errors joint)")
    return calibrate_session_folder(session, start_method="spawn", listener=listener)


def _snapshots(live: SessionCalibrator, fused: SessionSnapshot) -> ModuleSnapshots:
    """Each triad's live snapshot with the session's fused values and sigmas."""
    own = {s: c.snapshot() for s, c in live.calibrators.items()}
    t_s = next(iter(own.values())).t_s
    return ModuleSnapshots(t_s, {s: replace(own[s], values=fused.modules[s], sigma=fused.sigma[s]) for s in own})
