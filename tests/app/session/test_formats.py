"""The table of file formats: each claims its own files, by content, and no other's; a file of another
kind than a command wants is named as such; a file of no kind says what it is instead."""
import sys
from pathlib import Path

import pytest

from triadcal.app.recording.reader import Recording
from triadcal.app.session.formats import (
    CALIBRATION,
    FORMATS,
    RESULT,
    RUN,
    SESSION,
    FileKindError,
    expect,
    get_reader,
    load_result,
    read_as,
    unknown_file,
)
from triadcal.estimator.calfile import CalibrationFile
from triadcal.estimator.dynamic import EstimateTrack
from triadcal.estimator.multi.fixture import Fixture
from triadcal.estimator.multi.session import Session
from triadcal.estimator.multi.stand_result import StandResult
from triadcal.estimator.results import CalibrationResult
from triadcal.estimator.runfile import RunData
from triadcal.estimator.trajectory import HarmonicLaw

sys.path.insert(0, str(Path(__file__).parent))
from format_files import write_one_of_each  # noqa: E402

BY_NAME = {fmt.name: fmt for fmt in FORMATS}
# What each format's reader gives.
READ_AS = {"run": RunData, "run's sidecar": RunData, "result": CalibrationResult, "calibration file": CalibrationFile,
           "stand result": StandResult, "estimate track": EstimateTrack, "session folder": Session,
           "recording": Recording, "trajectory file": HarmonicLaw, "fixture file": Fixture}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    return write_one_of_each(tmp_path_factory.mktemp("formats"))


@pytest.fixture(scope="module")
def files(written):
    """The first file written of each format, by its name."""
    return {name: path for name, path in reversed(written)}


def test_every_format_has_a_file_to_be_tested_on_and_a_reader_result(written):
    assert {name for name, _ in written} == set(BY_NAME) == set(READ_AS)


def test_each_format_claims_its_own_files_and_no_other_s(written):
    for name, path in written:
        owners = [fmt.name for fmt in FORMATS if fmt.owns(path)]
        assert owners == [name], f"{path.name} is a {name}, claimed by {owners}"
        assert get_reader(path) is BY_NAME[name]


def test_each_format_s_reader_reads_its_own_files(written):
    for name, path in written:
        assert isinstance(BY_NAME[name].read(path), READ_AS[name]), path


def test_a_file_is_told_by_its_content_not_its_name(files, tmp_path):
    (tmp_path / "result.csv").write_bytes(files["calibration file"].read_bytes())
    assert get_reader(tmp_path / "result.csv") is CALIBRATION
    (tmp_path / "track.json").write_bytes(files["estimate track"].read_bytes())
    assert get_reader(tmp_path / "track.json") is BY_NAME["estimate track"]


@pytest.mark.parametrize("name, content, reason", [
    ("notes.txt", "hello\n", "neither a run (a CSV whose header has t_s,lambda1_deg"),
    ("forces.csv", "t_s,fx_g,fy_g,fz_g\n0,0,0,1\n", "nor an estimate track (a CSV whose header starts t_s,regime)"),
    ("broken.json", "{not json", "not valid JSON"),
    ("other.json", '{"format": "another-tool/3"}', "its format 'another-tool/3' is none of triadcal's"),
    ("plain.json", '{"K": [1, 2, 3]}', "a JSON file without the 'format' key"),
    ("empty", None, "a folder with neither a recording's header.json nor a session's session.json"),
])
def test_a_file_of_no_kind_says_what_it_is_instead(tmp_path, name, content, reason):
    path = tmp_path / name
    if content is None:
        path.mkdir()
    else:
        path.write_text(content)
    assert get_reader(path) is None and expect(path, RESULT) is None
    message = str(unknown_file(path))
    assert message.startswith(f"{name}: not a file triadcal reads: ") and reason in message


def test_a_missing_file_is_said_to_be_missing(tmp_path):
    assert get_reader(tmp_path / "gone.csv") is None
    assert str(unknown_file(tmp_path / "gone.csv")) == f"{tmp_path / 'gone.csv'}: no such file"


def test_a_file_of_another_kind_is_named_with_what_to_do_with_it(files):
    with pytest.raises(FileKindError) as error:
        expect(files["calibration file"], RUN, SESSION, flag="--run")
    assert str(error.value) == ("--run: SN-7.cal.json is a calibration file, not a run or a session folder: apply it "
                                "to a run with `triadcal apply SN-7.cal.json RUN.csv -o OUT.csv`")
    with pytest.raises(FileKindError, match="^plan.json is a trajectory file, not a calibration file: "):
        read_as(files["trajectory file"], CALIBRATION)
    assert expect(files["run"], RUN, SESSION) is RUN and expect(files["session folder"], RUN, SESSION) is SESSION


def test_a_result_is_read_from_a_result_or_a_calibration_file(files):
    from_calibration = load_result(files["calibration file"])
    assert from_calibration.method == "static"
    assert from_calibration.flat() == load_result(files["result"]).flat()
    with pytest.raises(FileKindError, match="^--results: stand.json is a stand result, not a result or a calibration"):
        load_result(files["stand result"], "--results")
