"""The command line imports a command's module only when that command is chosen (its start's speed
is benchmarks/cli_start.py's to measure): what `--version` and `--help` load, and that a command's
parser built alone is the one of the whole command line."""
import json
import subprocess
import sys

import pytest

from triadcal.app.cli import COMMANDS, build_parser, main
from triadcal.plugins.emulation.serve import DEVICES

HEAVY = ("numpy", "scipy", "matplotlib", "sqlalchemy")


def _heavy_modules_after(code: str) -> list[str]:
    report = f"\nimport json, sys\nprint(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)})))"
    done = subprocess.run([sys.executable, "-c", code + report], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize("code", [
    "import triadcal.app.cli",
    "from triadcal.app.cli import main\nfor flag in ('--version', '--help'):\n"
    "    try: main([flag])\n    except SystemExit: pass",
])
def test_the_command_line_and_its_version_and_help_import_no_numerical_library(code):
    assert _heavy_modules_after(code) == []


def _command_parsers(parser):
    return next(a for a in parser._actions if a.dest == "command").choices


def test_a_command_built_alone_has_the_options_and_help_it_has_on_the_whole_command_line():
    whole = _command_parsers(build_parser())
    assert list(whole) == list(COMMANDS)
    for name in COMMANDS:
        alone = _command_parsers(build_parser({name}))
        assert alone[name].format_help() == whole[name].format_help(), name
        unregistered = [key for key, other in alone.items() if other.description is None]
        assert unregistered == [key for key in COMMANDS if key != name]


def test_help_lists_every_command_with_its_line(capsys):
    with pytest.raises(SystemExit) as exited:
        main(["--help"])
    assert exited.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for name, command in COMMANDS.items():
        assert f"{name} {command.help}" in out, name


def test_a_command_s_help_shows_its_options(capsys):
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: triadcal calibrate") and "--levelling-from" in out


def test_emulate_s_help_line_names_every_emulated_device():
    assert all(device in COMMANDS["emulate"].help for device in DEVICES)
