"""What the window opens, without Qt: each kind in the view a live run fills, and each kind it has no view
for, or a file of no kind, as one line that names it (the session folder's opening: test_multi_module.py)."""
import sys
from pathlib import Path

import pytest

from triadcal.app.session.formats import FileKindError
from triadcal.app.session.opened_file import open_file

sys.path.insert(0, str(Path(__file__).parent))
from format_files import write_one_of_each  # noqa: E402


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return {name: path for name, path in reversed(write_one_of_each(tmp_path_factory.mktemp("opened")))}


def test_a_run_its_sidecar_and_a_recording_go_to_the_streams(files):
    run = open_file(files["run"])
    assert (run.kind, run.path, run.run.samples) == ("run", files["run"], 3400)
    sidecar = open_file(files["run's sidecar"])
    assert sidecar.kind == "run" and sidecar.path == files["run"] and sidecar.run.samples == run.run.samples
    for way_in in (files["recording"], files["recording"] / "meta.json"):
        recording = open_file(way_in)
        assert (recording.kind, recording.path, recording.run.samples) == ("recording", files["recording"], 100)


def test_a_result_and_a_calibration_file_go_to_the_results(files):
    result = open_file(files["result"])
    assert result.kind == "result" and result.result.method == "static" and result.run is None
    calibration = open_file(files["calibration file"])
    assert calibration.kind == "calibration file of module SN-7"
    assert calibration.result.flat() == result.result.flat()


def test_a_track_goes_to_the_estimates(files):
    opened = open_file(files["estimate track"])
    assert opened.kind == "estimate track" and len(opened.track) == 20 and opened.track.names == ("W0_x", "K_x")


@pytest.mark.parametrize("name, command", [
    ("stand result", "open the session folder it was fused from"),
    ("trajectory file", "`triadcal plan --trajectory plan.json`"),
    ("fixture file", "`triadcal simulate --fixture fixture.json`"),
])
def test_a_kind_without_a_view_is_named_with_what_to_do_with_it(files, name, command):
    with pytest.raises(FileKindError) as error:
        open_file(files[name])
    message = str(error.value)
    assert message.startswith(f"{files[name].name} is a {name}, which the window does not show: ")
    assert command in message and "\n" not in message


def test_a_file_of_no_kind_is_one_line(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(FileKindError, match=r"^notes\.txt: not a file triadcal reads: neither a run"):
        open_file(tmp_path / "notes.txt")
    with pytest.raises(FileKindError, match="gone.json: no such file"):
        open_file(tmp_path / "gone.json")
