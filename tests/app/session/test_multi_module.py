"""A session folder opened and saved without Qt: its session.json opens it too, and Save into
the session folder itself leaves every input as it was."""
import multiprocessing
import threading

import pytest

from triadcal.app.cli import main
from triadcal.app.session.job_listener import JobAborted
from triadcal.app.session.multi_module import calibrate_session_folder
from triadcal.app.session.opened_file import open_file
from triadcal.app.session.save_modules import REPORT_FILE, STAND_FILE, save_modules
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.requirements import stand_requirements

SHORTEST = ["--rate-hz", "100", "--still-s", "1", "--oscillation-s", "6"]


class Listener:
    def __init__(self):
        self.messages: list[str] = []

    def on_message(self, text: str) -> None:
        self.messages.append(text)


def test_session_json_opens_the_session_and_save_beside_it_leaves_the_inputs(tmp_path):
    folder = tmp_path / "session"
    assert main(["simulate", "--modules", "2", "--seed", "1", "--out", str(folder), *SHORTEST]) == 0
    opened = open_file(folder / "session.json")
    assert opened.kind == "session of 2 modules" and opened.path == folder
    inputs = {p: p.read_bytes() for p in opened.session.session.inputs}
    listener = Listener()
    written = save_modules(folder, opened.session, "op", "stand", stand_requirements(), 2.0,
                           {"calibration": True}, listener)
    assert {p.name for p in written} == {"SN-1-dynamic-result.json", "SN-2-dynamic-result.json", "SN-1.cal.json",
                                         "SN-2.cal.json", STAND_FILE}
    assert not (folder / REPORT_FILE).exists()
    assert {p: p.read_bytes() for p in inputs} == inputs
    assert CalibrationFile.load(folder / "SN-2.cal.json").record.run_file == "SN-2.csv"
    assert listener.messages[-1] == f"saved {folder / STAND_FILE}"


class AbortingListener(Listener):
    """Asks to abort as soon as the first module's filter is reported done."""

    def __init__(self):
        super().__init__()
        self.progress: list[tuple[float, float, str]] = []
        self.abort_event = threading.Event()

    def on_progress(self, elapsed: float, total: float, unit: str = "s") -> None:
        self.progress.append((elapsed, total, unit))
        if elapsed >= 1:
            self.abort_event.set()


def test_a_session_reports_each_module_and_an_abort_ends_its_workers(tmp_path):
    folder = tmp_path / "session"
    assert main(["simulate", "--modules", "4", "--seed", "2", "--out", str(folder), *SHORTEST]) == 0
    listener = AbortingListener()
    with pytest.raises(JobAborted):
        calibrate_session_folder(folder, processes=2, start_method="spawn", listener=listener)
    # 0 of 4 first, then the module(s) done before the abort was seen: never all four.
    assert listener.progress[0] == (0, 4, "modules")
    assert 1 <= listener.progress[-1][0] < 4 and {unit for *_, unit in listener.progress} == {"modules"}
    assert any(line.endswith("filtered (1 of 4 modules)") for line in listener.messages)
    assert not multiprocessing.active_children()  # the pool's workers are gone
