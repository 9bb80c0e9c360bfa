"""A job's failure in one line: bad input (an InputError) in its own words, anything else as before."""
import pytest

from triadcal.app.gui.workers import Worker
from triadcal.estimator.runfile import RunFileError


def _failure(job) -> tuple[list[str], list[str]]:
    worker = Worker(job, name="open")
    shown, logged = [], []
    worker.failed.connect(shown.append)
    worker.message.connect(logged.append)
    worker.run()  # in this thread: the signals reach the lists at once
    return shown, logged


def _raise(exc: Exception):
    def job(listener):
        raise exc
    return job


def test_bad_input_is_shown_and_logged_in_its_own_words(qtbot):
    message = "run.csv: row 3: 4 columns, the header names 6"
    shown, logged = _failure(_raise(RunFileError(message)))
    assert shown == [message]
    assert logged == [f"open failed: {message}"]


@pytest.mark.parametrize("exc, shown_as, logged_as", [
    (ValueError("no such preset"), "no such preset", "ValueError: no such preset"),
    (ZeroDivisionError("division by zero"), "division by zero", "ZeroDivisionError: division by zero"),
    (KeyError(), "KeyError", "KeyError"),
])
def test_any_other_failure_is_shown_by_its_message_and_logged_with_its_class(qtbot, exc, shown_as, logged_as):
    shown, logged = _failure(_raise(exc))
    assert shown == [shown_as]
    assert logged == [f"open failed: {logged_as}"]
