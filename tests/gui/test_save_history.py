"""The wizard's Save step stores the calibration in the history, on either backend, with the
report's path and the run's hash; with the server down it goes to the offline queue."""
import errno
import os
from types import SimpleNamespace

import numpy as np
import pytest

from triadcal.app.history import HistoryStore
from triadcal.app.history.fingerprint import file_sha256
from triadcal.app.session.save import save_session
from triadcal.estimator.atomic import WriteError
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import read_run
from triadcal.estimator.simulate import preset, simulate, with_overrides
from triadcal.estimator.trajectory import StaticPlan


class Listener:
    def __init__(self):
        self.messages: list[str] = []

    def on_message(self, text: str) -> None:
        self.messages.append(text)


def session_with_a_dynamic_result():
    """A session as the wizard leaves it, cut to what Save reads: a (short) run and its result."""
    rng = np.random.default_rng(1)
    simulated = simulate(with_overrides(preset("static-12", rng), trajectory=StaticPlan.standard(12, dwell_s=1.0)), rng)
    result = CalibrationResult("dynamic", simulated.truth.values, None, 100.0, simulated.run.samples)
    return SimpleNamespace(results={"dynamic": result}, runs={"dynamic": simulated.run}, recordings={}, tracks={})


def test_save_stores_the_calibration_with_the_run_hash(history_db, tmp_path):
    listener = Listener()
    what = {"calibration": True, "recording": True, "history": True}
    save_session(tmp_path / "out", "SN 7", "op", "SDA-15", "dynamic", session_with_a_dynamic_result(), None, what,
                 listener, history_db=history_db)
    with HistoryStore(history_db) as store:
        [stored] = store.calibrations("SN 7")
        back = store.document(stored.id)
    run_csv = tmp_path / "out" / "SN_7-dynamic-run.csv"
    assert read_run(run_csv).samples > 0 and stored.run_sha256 == file_sha256(run_csv)
    assert back.record.run_file == run_csv.name and stored.method == "dynamic"
    assert listener.messages[-1].startswith(f"stored calibration {stored.id} of module SN 7")


def test_save_with_the_server_down_keeps_the_calibration_in_the_offline_queue(tmp_path):
    listener = Listener()
    save_session(tmp_path / "out", "SN 8", "op", "SDA-15", "dynamic", session_with_a_dynamic_result(), None,
                 {"calibration": True, "history": True}, listener, history_db=f"postgresql://lab@/h?host={tmp_path}")
    assert "the server is unreachable" in listener.messages[-1] and "offline queue" in listener.messages[-1]
    [queue] = (tmp_path / "home" / "offline-queue").glob("*.sqlite")
    with HistoryStore(str(queue)) as waiting:
        assert [c.serial for c in waiting.calibrations("SN 8")] == ["SN 8"]


def test_a_recording_is_copied_file_by_file_whole_or_not_at_all(tmp_path, monkeypatch):
    recording = tmp_path / "recording"
    recording.mkdir()
    (recording / "outputs.f64").write_bytes(np.arange(5000.0).tobytes())
    (recording / "meta.json").write_text('{"method": "dynamic"}\n')
    session = SimpleNamespace(results={}, runs={}, recordings={"dynamic": recording}, tracks={})

    def save(folder):
        save_session(folder, "SN 9", "op", "SDA-15", "dynamic", session, None, {"recording": True}, Listener())
        return folder / "SN_9-dynamic-recording"

    def contents(folder):
        return {p.name: p.read_bytes() for p in folder.iterdir()}

    assert contents(save(tmp_path / "saved")) == contents(recording)
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left")))
    with pytest.raises(WriteError, match="not written \\(No space left\\)"):
        save(tmp_path / "full")
    assert contents(tmp_path / "full" / "SN_9-dynamic-recording") == {}
