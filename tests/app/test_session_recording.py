"""A module that samples several triads at once records a session: one recording, then one run
per triad in the session format, calibrated jointly; each triad against the simulator's truth."""
from dataclasses import replace

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.app.recording.reader import RecordingError, read_recording, recording_to_run, recording_to_session
from triadcal.app.recording.recorder import Recorder
from triadcal.app.session.devices import ConnectedDevices
from triadcal.app.session.profile import DeviceChoice
from triadcal.app.session.runner import ProcedureRunner
from triadcal.estimator.multi.fixture_file import read_fixture
from triadcal.estimator.multi.joint import calibrate_session
from triadcal.estimator.multi.session import read_session, write_session
from triadcal.estimator.runfile import read_run
from triadcal.estimator.trajectory import HarmonicLaw
from triadcal.plugins.manager import load_plugins
from triadcal.resources import resource_dir

SETTINGS = {"seed": 3, "sample_rate_hz": 100.0, "chunk_s": 1.0}
SHORT_LAW = replace(HarmonicLaw(), still_s=2.0, oscillation_s=25.0)


def connect(modules: int, **options) -> ConnectedDevices:
    choices = {"stand": DeviceChoice("sim", SETTINGS), "module": DeviceChoice("sim", {**SETTINGS, "modules": modules}),
               "level": DeviceChoice("sim", SETTINGS)}
    return ConnectedDevices.open(load_plugins().registry, choices, instant=True, **options)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Three triads on the simulated stand, run through the procedure runner and recorded."""
    folder = tmp_path_factory.mktemp("session-recording")
    devices = connect(3, several_triads=True)
    try:
        module = devices.module
        recorder = Recorder(folder / "rec", fixture=module.fixture)
        outcome = ProcedureRunner(devices.stand, module, SHORT_LAW, clock=devices.context.clock,
                                  recorder=recorder, level=devices.level).run()
    finally:
        devices.close()
    assert outcome.complete, outcome.message
    return folder, read_recording(outcome.recording), module.triad_configs


def test_the_recording_holds_every_triads_outputs_on_one_time_base(recorded):
    _, recording, configs = recorded
    assert recording.fixture.serials == ("SN-1", "SN-2", "SN-3") == tuple(configs)
    assert recording.outputs.shape[1] == 1 + 9 + 3  # t, w1..w9, lost and the two raw stamps
    runs = recording_to_session(recording)
    assert list(runs) == ["SN-1", "SN-2", "SN-3"]
    first = runs["SN-1"]
    for serial, run in runs.items():
        assert np.array_equal(run.t, first.t) and np.array_equal(run.angles_rad, first.angles_rad)
        assert run.meta.R_nominal_mm == pytest.approx(tuple(1e3 * r for r in configs[serial].R_nominal_m))
    assert not np.allclose(runs["SN-1"].outputs, runs["SN-2"].outputs)  # each triad its own outputs
    with pytest.raises(RecordingError, match="holds 3 triads .SN-1, SN-2, SN-3.; export it as a session folder"):
        recording_to_run(recording)


def test_each_triad_calibrates_to_its_own_truth_with_honest_sigmas(recorded):
    # 54 normalised errors of a 25 s run: the largest may pass 3 (3.5 here, K_z of SN-2; seeds
    # 3-6 pooled 216 at RMS 1.04), so the bound is 4 on each and the pooled RMS is checked.
    folder, recording, configs = recorded
    write_session(folder / "session", recording_to_session(recording))
    joint = calibrate_session(read_session(folder / "session"), processes=2)
    assert list(joint.modules) == list(configs)
    pooled = []
    for serial, result in joint.modules.items():
        truth = configs[serial].truth.as_result().flat()
        values, sigma = result.flat(), result.flat_sigma()
        z = {k: (values[k] - truth[k]) / sigma[k] for k in values if values[k] is not None and k in truth}
        assert {"delta_lambda2", "gamma_y", "dR_x", "W0_z"} <= set(z)  # the level reading makes all observable
        assert max(abs(v) for v in z.values()) < 4.0, (serial, {k: round(v, 2) for k, v in z.items()})
        pooled += list(z.values())
    assert 0.6 < np.sqrt(np.mean(np.square(pooled))) < 1.4


def test_a_window_run_refuses_a_module_with_several_triads():
    with pytest.raises(ValueError, match="module 'sim' samples 2 triads .SN-1, SN-2.; a run here calibrates one"):
        connect(2)


def test_record_and_recording_export_a_session_folder(tmp_path, capsys):
    assert main(["record", "--instant", "--module-set", "modules=2", "--set", "sample_rate_hz=20",
                 "--out", str(tmp_path / "rec"), "--export", str(tmp_path / "session")]) == 0
    assert "wrote the session" in capsys.readouterr().out
    session = read_session(tmp_path / "session")
    assert [m.serial for m in session.modules] == ["SN-1", "SN-2"]
    assert main(["recording", str(tmp_path / "rec"), "--export", str(tmp_path / "again")]) == 0
    assert "a module of 2 triads: SN-1, SN-2" in capsys.readouterr().out
    again = read_session(tmp_path / "again")
    for first, second in zip(session.modules, again.modules, strict=True):
        assert np.array_equal(read_run(first.csv_path).outputs, read_run(second.csv_path).outputs)


def test_the_simulated_module_samples_a_fixtures_triads():
    fixture = read_fixture(resource_dir("fixtures") / "example-8.json")
    choices = {"stand": DeviceChoice("sim", SETTINGS),
               "module": DeviceChoice("sim", {**SETTINGS, "fixture": str(resource_dir("fixtures") / "example-8.json")})}
    devices = ConnectedDevices.open(load_plugins().registry, choices, instant=True, several_triads=True)
    try:
        module = devices.module
        assert module.fixture == fixture and module.output_columns == 24
        module.start()
        block = module.read_outputs()
        assert block.outputs.shape == (len(block.t_s), 24) and len(block.t_s) > 0
        # Each triad's outputs are its own rig's: its truth at its place on the platter.
        assert [c.R_nominal_m for c in module.triad_configs.values()] == \
            [tuple(r / 1e3 for r in R) for R in fixture.R_nominal_mm]
    finally:
        devices.close()
