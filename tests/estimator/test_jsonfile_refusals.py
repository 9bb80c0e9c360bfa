"""Every JSON file triadcal reads: a huge number or a path that is no regular file is one line, never a traceback."""
import os
import re
from pathlib import Path

import numpy as np
import pytest

from triadcal.app.cli import main
from triadcal.estimator.jsonfile import read_json
from triadcal.estimator.model import LevelCheck
from triadcal.estimator.runfile import RunData, RunMeta, write_run

ROOT = Path(__file__).resolve().parents[2]


class Refused(Exception):
    pass


@pytest.fixture
def run_csv(tmp_path):
    t = np.arange(50) / 100.0
    path = tmp_path / "run.csv"
    write_run(path, RunData(t, np.zeros((50, 2)), np.ones((50, 3)), RunMeta(level_check=LevelCheck(0.25, 0.5))))
    return path


@pytest.mark.parametrize("number", ["1" * 5000, "-" + "9" * 5000, "1e400", "-1e400", "0." + "1" * 5000, "NaN",
                                    "Infinity"])
def test_a_huge_or_non_finite_number_is_refused_naming_the_file(tmp_path, number):
    path = tmp_path / "doc.json"
    path.write_text(f'{{"K": [1.0, {number}]}}')
    with pytest.raises(Refused, match=r"^doc\.json: .*number") as caught:
        read_json(path, Refused)
    assert "\n" not in str(caught.value) and len(str(caught.value)) < 200


def test_ordinary_numbers_still_read(tmp_path):
    path = tmp_path / "doc.json"
    path.write_text('{"n": 18446744073709551615, "x": -1.2345678901234567e-300, "y": 1e308}')
    assert read_json(path, Refused) == {"n": 2**64 - 1, "x": -1.2345678901234567e-300, "y": 1e308}


def test_a_directory_is_refused_naming_it(tmp_path):
    (tmp_path / "doc.json").mkdir()
    with pytest.raises(Refused, match=r"doc\.json: is a directory"):
        read_json(tmp_path / "doc.json", Refused)


@pytest.mark.timeout(10)
def test_a_fifo_is_refused_without_reading_it(tmp_path):
    os.mkfifo(tmp_path / "doc.json")  # reading it would wait for a writer forever
    with pytest.raises(Refused, match=r"doc\.json: not a regular file"):
        read_json(tmp_path / "doc.json", Refused)


def test_a_sidecar_with_a_5000_digit_number_is_one_line(run_csv, capsys):
    sidecar = run_csv.with_suffix(".json")
    sidecar.write_text(sidecar.read_text().replace('"format"', f'"huge": {"7" * 5000}, "format"', 1))
    assert main(["calibrate", str(run_csv), "--method", "static"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "run.json" in err and "number" in err and "Traceback" not in err


def test_a_sidecar_that_is_a_directory_is_one_line(run_csv, capsys):
    sidecar = run_csv.with_suffix(".json")
    sidecar.unlink()
    sidecar.mkdir()
    assert main(["calibrate", str(run_csv), "--method", "static"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "run.json: is a directory" in err


@pytest.mark.parametrize("name", ["header", "profile"])
def test_the_app_json_readers_refuse_alike(tmp_path, name):
    from triadcal.app.recording.reader import RecordingError, read_recording
    from triadcal.app.session.profile import ProfileError, load_profile

    path = tmp_path / ("header.json" if name == "header" else "lab.json")
    path.write_text(f'{{"format": "x", "n": {"1" * 5000}}}')
    with pytest.raises((RecordingError, ProfileError), match="number"):
        read_recording(tmp_path) if name == "header" else load_profile(str(path))


# Where json.loads may appear outside jsonfile.py: text that is not a file the tool reads.
NOT_FILES = {
    "app/gui/session_memory.py": "QSettings values",
    "plugins/settings.py": "a setting typed into a form",
    "app/history/migrations/versions/0003_station_hashes_parameter_order.py": "documents held in the database",
    "app/history/salvage.py": "documents held in a damaged queue's database",
}


def test_every_json_file_is_read_through_read_json():
    bypass = []
    for folder in ("app", "estimator", "plugins"):
        for path in (ROOT / folder).rglob("*.py"):
            where = path.relative_to(ROOT).as_posix()
            if where != "estimator/jsonfile.py" and where not in NOT_FILES and \
                    re.search(r"\bjson\.loads?\(", path.read_text()):
                bypass.append(where)
    assert bypass == []
