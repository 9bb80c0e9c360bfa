"""The engine's process: calls go in, batched events come out, Abort reaches a running job, and a
process that dies is reported in one line."""
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from triadcal.app.session.engine_process import EngineProcess, failure_lines
from triadcal.estimator.runfile import RunFileError

sys.path.insert(0, str(Path(__file__).parent))  # the spawned worker imports the toy engine by name, too
from engine_toy import ToyEngine  # noqa: E402

DEADLINE_S = 60.0  # a guard against a hung worker, not a measure of speed


def events_until_outcome(engine):
    """Poll until the running job's outcome (a real wait: the job runs in another process)."""
    events, deadline = [], time.monotonic() + DEADLINE_S
    while engine.busy:
        assert time.monotonic() < deadline, f"no outcome after {DEADLINE_S:.0f} s: {events}"
        events += engine.poll()
        time.sleep(0.01)
    return events + engine.poll()


@pytest.fixture
def engine():
    process = EngineProcess(ToyEngine, 2.5)
    yield process
    process.close()


def test_a_call_reports_in_order_then_its_result(engine):
    job = engine.call("scaled", 4.0)
    events = events_until_outcome(engine)
    assert [(e.kind, e.job) for e in events] == [("phase", job), ("message", job), ("succeeded", job)]
    assert events[-1].payload == (10.0,)


def test_samples_of_many_calls_arrive_whole_and_progress_as_its_latest(engine):
    engine.call("stream", 200)
    events = events_until_outcome(engine)
    t = np.concatenate([e.payload[0] for e in events if e.kind == "samples"])
    assert np.array_equal(t, np.arange(2000))  # every sample once, in order
    progress = [e.payload for e in events if e.kind == "progress"]
    assert progress[-1] == (200.0, 200.0, "s") and len(progress) < 200  # merged between flushes
    assert events[-1].kind == "succeeded" and events[-1].payload == (2000,)


def test_abort_reaches_a_running_job_and_the_next_call_runs(engine):
    job = engine.call("until_aborted")
    deadline = time.monotonic() + DEADLINE_S
    seen = []
    while not any(e.kind == "message" for e in seen):
        assert time.monotonic() < deadline
        seen += engine.poll()
        time.sleep(0.01)
    engine.abort()
    assert events_until_outcome(engine)[-1].kind == "aborted"
    assert engine.call("scaled", 1.0) == job + 1
    assert events_until_outcome(engine)[-1].payload == (2.5,)


def test_a_failure_is_one_line_and_a_dead_process_is_said(engine):
    engine.call("fails")
    failed = events_until_outcome(engine)[-1]
    assert failed.kind == "failed" and failed.payload[0] == "the file x.csv has no column t_s"
    with pytest.raises(RuntimeError, match="still running"):
        engine.call("dies")
        engine.call("scaled", 1.0)
    died = events_until_outcome(engine)[-1]
    assert died.kind == "died" and "exit code 3" in died.payload[0]


def test_bad_input_is_shown_and_logged_in_its_own_words():
    message = "run.csv: row 3: 4 columns, the header names 6"
    assert failure_lines(RunFileError(message)) == (message, message)


@pytest.mark.parametrize("exc, shown_as, logged_as", [
    (ValueError("no such preset\nmore"), "no such preset", "ValueError: no such preset\nmore"),
    (ZeroDivisionError("division by zero"), "division by zero", "ZeroDivisionError: division by zero"),
    (KeyError(), "KeyError", "KeyError"),
])
def test_any_other_failure_is_shown_by_its_message_and_logged_with_its_class(exc, shown_as, logged_as):
    assert failure_lines(exc) == (shown_as, logged_as)
