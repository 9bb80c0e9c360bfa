"""The command line catches "the input is wrong" once: an InputError from any command is one line
`triadcal CMD: error: MESSAGE` with exit status 2; any other exception is not the user's and stays a traceback."""
import ast
from pathlib import Path

import pytest

import triadcal.app.commands.ports as ports
from triadcal.app.cli import main
from triadcal.app.commands.errors import CliError
from triadcal.app.history.errors import HistoryError, ServerUnreachable
from triadcal.app.recording.reader import RecordingError
from triadcal.app.session.formats import FileKindError
from triadcal.app.session.profile import ProfileError
from triadcal.estimator.errors import InputError
from triadcal.plugins.api import SettingsError

COMMANDS_DIR = Path(ports.__file__).parent


def test_the_app_s_input_errors_are_input_errors():
    for error in (CliError, HistoryError, ServerUnreachable, RecordingError, FileKindError, ProfileError):
        assert issubclass(error, InputError), error


def _failing(exc: Exception):
    def run(args):
        raise exc
    return run


@pytest.mark.parametrize("exc", [SettingsError("url: not set; name the port"), CliError("--db: a typo")])
def test_an_input_error_of_any_kind_is_one_line_and_exit_2(monkeypatch, capsys, exc):
    monkeypatch.setattr(ports, "run", _failing(exc))
    assert main(["ports"]) == 2
    assert capsys.readouterr().err == f"triadcal ports: error: {exc}\n"


def test_any_other_error_is_not_caught(monkeypatch):
    monkeypatch.setattr(ports, "run", _failing(RuntimeError("a bug")))
    with pytest.raises(RuntimeError, match="a bug"):
        main(["ports"])


def test_no_command_imports_the_command_line_back():
    importers = []
    for path in COMMANDS_DIR.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "triadcal.app.cli":
                importers.append(path.name)
    assert importers == []
