"""Broken streams: a stamp 1e9 s ahead, time going back, a burst of repeated stamps, damaged
recording files. The recording keeps every raw row; the live stream and the export repair
what the counter (or the receive times) can place, drop the rest with a count, and the
recording stays readable (docs/recording.md, "Broken streams")."""
from __future__ import annotations

import numpy as np
import pytest

import triadcal.plugins.manager as manager
from triadcal.app.acquisition.stamps import StampChecker
from triadcal.app.cli import main
from triadcal.app.recording.reader import read_recording, recording_to_run
from triadcal.estimator.runfile import RunFileError, RunMeta, read_meta, read_run, sidecar_path
from triadcal.plugins import hookimpl
from triadcal.plugins.api import OutputBlock
from triadcal.plugins.settings import Setting
from triadcal.plugins.sim.devices import MODULE_SETTINGS, SimModule
from triadcal.plugins.wire import DeviceTimeSync

GLITCH_AT_S = 15.0


def broken(t: np.ndarray, glitch: str, at: float) -> np.ndarray:
    """The stamps t as a broken stream sends them."""
    t = t.copy()
    if glitch == "ahead":
        t[np.abs(t - at) < 0.005] += 1e9
    elif glitch == "back":
        t[t >= at] -= 5.0
    elif glitch == "repeats":
        t[(t >= at) & (t < at + 0.2)] = at
    return t


class BrokenModule(SimModule):
    """The simulated module with a broken clock: on the host's time base (`clock` host), or a
    board clock of its own put on the host's by plugins.wire.DeviceTimeSync (`clock` board)."""

    def __init__(self, settings, context):
        settings = dict(settings)
        self.glitch, self.clock = settings.pop("glitch"), settings.pop("clock")
        super().__init__(settings, context)
        self._sync = DeviceTimeSync(context.clock)
        self._glitch_at = np.inf

    def start(self) -> None:
        super().start()
        self._glitch_at = self.session.context.clock.now() + GLITCH_AT_S

    def read_outputs(self) -> OutputBlock:
        block = super().read_outputs()
        t = broken(block.t_s, self.glitch, self._glitch_at)
        if self.clock == "host":
            return OutputBlock(t, block.outputs, block.unit, block.lost)
        board = t + 1000.0  # the board's clock started 1000 s before the host's
        stamped = np.array([self._sync.stamp(x) for x in board]).reshape(-1, 2)
        return OutputBlock(stamped[:, 0], block.outputs, block.unit, block.lost, board, stamped[:, 1])


class BrokenPlugin:
    @hookimpl
    def triadcal_register_devices(self, registry) -> None:
        registry.add_module("broken", BrokenModule, settings=MODULE_SETTINGS.with_settings(
            Setting("glitch", "none", "how the stamps break", choices=("none", "ahead", "back", "repeats")),
            Setting("clock", "host", "whose clock stamps", choices=("host", "board"))))


@pytest.fixture
def with_broken_module(monkeypatch):
    load = manager.load_plugins
    monkeypatch.setattr(manager, "load_plugins", lambda **kw: load(extra={"broken": BrokenPlugin()}))


def record(tmp_path, name: str, glitch: str, clock: str) -> int:
    return main(["record", "--instant", "--module", "broken", "--module-set", f"glitch={glitch}",
                 "--module-set", f"clock={clock}", "--trajectory", "static-6", "--dwell-s", "8", "--move-s", "6",
                 "--set", "preset=static-12", "--set", "seed=3", "--out", str(tmp_path / name),
                 "--export", str(tmp_path / f"{name}.csv")])


@pytest.fixture(scope="module")
def clean_run(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("clean")
    with pytest.MonkeyPatch.context() as patch:
        load = manager.load_plugins
        patch.setattr(manager, "load_plugins", lambda **kw: load(extra={"broken": BrokenPlugin()}))
        assert record(tmp_path, "clean", "none", "host") == 0
    return read_run(tmp_path / "clean.csv")


@pytest.mark.parametrize("clock", ["host", "board"])
@pytest.mark.parametrize("glitch,reason,count", [("ahead", "jump", 1), ("back", "reversal", 6351),
                                                  ("repeats", "duplicate", 19)])
def test_a_broken_stream_records_exports_and_reads_as_the_clean_one(
        tmp_path, capsys, with_broken_module, clean_run, glitch, reason, count, clock):
    assert record(tmp_path, "rec", glitch, clock) == 0
    err = capsys.readouterr().err
    assert f"rec: outputs: time stamps that jump, go back or repeat: {count} readings repaired by the counter " \
           f"({count} {reason})" in err
    run = read_run(tmp_path / "rec.csv")  # time strictly increasing: calibrate reads it
    assert run.meta.extra["recording"]["repaired_stamps"] == {"outputs": {reason: count}}
    np.testing.assert_array_equal(run.outputs, clean_run.outputs)  # every sample kept, none forged
    np.testing.assert_allclose(run.t, clean_run.t, atol=1e-6)
    np.testing.assert_allclose(run.angles_rad, clean_run.angles_rad, atol=1e-9)
    assert main(["recording", str(tmp_path / "rec")]) == 0  # the recording still reads
    assert "readings repaired by the counter" in capsys.readouterr().err


@pytest.mark.parametrize("glitch", ["ahead", "back", "repeats"])
def test_the_live_stream_feeds_the_filters_the_clean_stream(tmp_path, monkeypatch, glitch):
    from triadcal.app.session.devices import ConnectedDevices
    from triadcal.app.session.profile import DeviceChoice
    from triadcal.app.session.runner import ProcedureRunner
    from triadcal.estimator.trajectory import StaticPlan

    plugins = manager.load_plugins(extra={"broken": BrokenPlugin()})
    live = {}
    for name in ("none", glitch):
        settings = {"preset": "static-12", "seed": 3, "glitch": name, "clock": "host"}
        devices = ConnectedDevices.open(plugins.registry, {"stand": DeviceChoice("sim", {"preset": "static-12",
                                                                                          "seed": 3}),
                                                           "module": DeviceChoice("broken", settings)}, instant=True)
        runner = ProcedureRunner(devices.stand, devices.module, StaticPlan.standard(6, dwell_s=8.0, move_s=6.0),
                                 clock=devices.context.clock)
        chunks = []
        runner.subscribe(chunks.append)
        try:
            assert runner.run().complete
        finally:
            devices.close()
        live[name] = [np.concatenate([getattr(c, key) for c in chunks]) for key in ("t_s", "angles_rad", "outputs")]
    for clean, repaired in zip(live["none"], live[glitch]):
        np.testing.assert_allclose(repaired, clean, atol=1e-9)


def truth_and(glitch: str) -> tuple[np.ndarray, np.ndarray]:
    true = 100.0 + np.arange(2000) * 0.01
    return true, broken(true, glitch, 107.0)


@pytest.mark.parametrize("blocks", [1, 7, 400, 2000])  # one block, as the export; many, as the live stream
@pytest.mark.parametrize("glitch", ["ahead", "back", "repeats", "none"])
def test_the_checks_put_each_reading_where_its_counter_says(glitch, blocks):
    true, stamps = truth_and(glitch)
    checker = StampChecker(1)
    rows = np.arange(len(true), dtype=float)[:, None]
    out = [checker.feed(stamps[part], rows[part]) for part in np.array_split(np.arange(len(true)), blocks)]
    out.append(checker.finish())
    t, kept = np.concatenate([o[0] for o in out]), np.concatenate([o[1] for o in out])[:, 0].astype(int)
    np.testing.assert_array_equal(kept, np.arange(len(true)))
    np.testing.assert_allclose(t, true, atol=1e-9)
    assert checker.counts.dropped == {}


def test_a_step_back_or_a_jump_ahead_the_receive_times_deny_is_moved_a_gap_they_confirm_is_kept():
    true = 100.0 + np.arange(2000) * 0.01
    received = true + 0.003
    for shift, moved in ((-5.0, True), (1e9, True), (3.0, False)):
        stamps = true + 1000.0
        stamps[700:] += shift
        arrivals = received.copy()
        if not moved:  # a gap the counter did not see: the receive times say it was there
            arrivals[700:] += shift
        checker = StampChecker(1)
        t = np.concatenate([checker.feed(stamps, np.zeros((2000, 1)), 0, arrivals)[0], checker.finish()[0]])
        np.testing.assert_allclose(t, stamps if not moved else true + 1000.0, atol=1e-9)


def test_what_cannot_be_placed_is_dropped_and_counted():
    true = 100.0 + np.arange(2000) * 0.01
    stamps = true.copy()
    stamps[700:] -= 5.0  # the clock steps back, and the reading before the step is no number
    stamps[699] = np.nan
    checker = StampChecker(1)
    t = np.concatenate([checker.feed(stamps, np.zeros((2000, 1)))[0], checker.finish()[0]])
    assert len(t) == 1999 and np.all(np.diff(t) > 0)
    assert checker.counts.dropped == {"invalid": 1} and checker.counts.repaired == {"reversal": 1300}


def test_a_gap_without_a_counter_and_an_irregular_stream_pass_unchanged():
    rng = np.random.default_rng(1)
    for stamps in (np.r_[np.arange(700), np.arange(900, 2000)] * 0.01, np.cumsum(rng.exponential(0.01, 3000))):
        checker = StampChecker(1)
        parts = np.array_split(np.arange(len(stamps)), 300)
        t = np.concatenate([checker.feed(stamps[p], np.zeros((len(p), 1)))[0] for p in parts]
                           + [checker.finish()[0]])
        np.testing.assert_array_equal(t, stamps)
        assert checker.counts.repaired == checker.counts.dropped == {}


@pytest.mark.parametrize("damage", ["random", "truncated"])
def test_a_damaged_file_reads_what_is_whole_and_says_what_it_ignored(tmp_path, capsys, with_broken_module,
                                                                    clean_run, damage):
    assert record(tmp_path, "rec", "none", "host") == 0
    outputs = tmp_path / "rec" / "outputs.f64"
    size = outputs.stat().st_size
    if damage == "random":
        with open(outputs, "ab") as f:
            f.write(np.random.default_rng(2).bytes(1000))
        said = f"{outputs}: ignored 1000 bytes (17 rows of 56 bytes that are no readings and a partial row of " \
               f"48 bytes at the end)"
    else:
        with open(outputs, "r+b") as f:
            f.truncate(size - 13)
        said = f"{outputs}: ignored 43 bytes (a partial row of 43 bytes at the end)"
    capsys.readouterr()
    assert main(["recording", str(tmp_path / "rec"), "--export", str(tmp_path / "again.csv")]) == 0
    err = capsys.readouterr().err
    assert err == f"warning: {said}\n"
    run = read_run(tmp_path / "again.csv")
    assert run.meta.extra["recording"]["ignored_bytes"] == [said]
    assert outputs.stat().st_size == size + (1000 if damage == "random" else -13)  # the file as it was
    # the torn last sample came after the trajectory's end: every paired one is whole
    np.testing.assert_array_equal(run.outputs, clean_run.outputs)


def test_dropped_samples_in_the_sidecar_round_trip_and_a_bad_one_is_one_line(tmp_path):
    from triadcal.estimator.jsonfile import write_json

    meta = RunMeta(dropped_samples={"outputs": {"invalid": 2}})
    path = tmp_path / "run.json"
    write_json(path, meta.to_json())
    assert read_meta(path).dropped_samples == {"outputs": {"invalid": 2}}
    assert "dropped_samples" not in RunMeta().to_json()  # absent when nothing was dropped: sidecars as before
    write_json(path, {**meta.to_json(), "dropped_samples": {"outputs": {"invalid": -1}}})
    with pytest.raises(RunFileError, match="run.json: key 'dropped_samples' must map each stream to counts"):
        read_meta(path)


def test_the_recording_reader_refits_on_repaired_stamps(tmp_path, with_broken_module):
    assert record(tmp_path, "rec", "ahead", "board") == 0
    recording = read_recording(tmp_path / "rec")
    assert np.ptp(recording.outputs[:, -2]) > 1e8  # the raw row is kept as it came
    assert recording_to_run(recording).samples == read_run(tmp_path / "rec.csv").samples
    assert sidecar_path(tmp_path / "rec.csv").exists()
