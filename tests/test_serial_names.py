"""Serials are data: whatever a module's serial is, a session's files never collide, and a serial
that cannot name a file is refused in one line before any work."""
from __future__ import annotations

import json

import pytest

from triadcal.app.cli import main
from triadcal.app.commands.calibrate_session import STAND_FILE
from triadcal.app.session import save_modules
from triadcal.estimator.multi.fixture import RESERVED_STEMS, SerialNameError, serial_file_stem
from triadcal.estimator.multi.fixture_file import FixtureFileError, fixture_from_json
from triadcal.estimator.multi.session import SESSION_FILE


def fixture_file(path, *serials):
    doc = {"format": "triadcal-fixture/1", "name": "test",
           "modules": [{"serial": s, "R_nominal_mm": [130.0, 25.0 * k, 36.0]} for k, s in enumerate(serials)]}
    path.write_text(json.dumps(doc))
    return path


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


def test_the_reserved_stems_are_the_session_folders_own_files():
    stems = {name.removesuffix(".json") for name in (SESSION_FILE, STAND_FILE, save_modules.STAND_FILE)}
    assert stems <= RESERVED_STEMS


@pytest.mark.parametrize("serial", ["", "  ", ".", "..", "a/b", "a\\b", "SN\x1b[31m", "SN\n1", "A" * 101,
                                    "stand", "Stand", "SESSION", "con", "NUL.1"])
def test_a_serial_that_cannot_name_a_modules_files_is_refused(serial):
    with pytest.raises(SerialNameError):
        serial_file_stem(serial)


@pytest.mark.parametrize("serial", ["SN-1", "ADXL_001", "stand.1", "sessions", "A" * 100])
def test_a_serial_that_can_is_its_own_stem(serial):
    assert serial_file_stem(serial) == serial


@pytest.mark.parametrize("serial, reason", [("stand", "stand.json"), ("session", "session.json"),
                                            ("..", "would name a folder"), ("A" * 300, "300 characters")])
def test_a_fixture_with_a_serial_that_would_collide_is_refused_before_any_work(tmp_path, capsys, serial, reason):
    fixture = fixture_file(tmp_path / "fixture.json", "SN-1", serial)
    out = tmp_path / "session"
    assert main(["simulate", "--fixture", str(fixture), "--rate-hz", "20", "--oscillation-s", "5",
                 "--out", str(out)]) == 2
    err = one_line(capsys)
    assert "fixture.json: module 2" in err and reason in err
    assert not out.exists()


def test_serials_that_differ_only_in_case_are_one_file_on_a_case_blind_disk():
    with pytest.raises(FixtureFileError, match="listed twice"):
        fixture_from_json({"format": "triadcal-fixture/1", "modules": [
            {"serial": "sn-1", "R_nominal_mm": [1, 2, 3]}, {"serial": "SN-1", "R_nominal_mm": [1, 2, 3]}]}, "f.json")


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("serials") / "session"
    assert main(["simulate", "--modules", "2", "--rate-hz", "20", "--oscillation-s", "10", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("serial", ["stand", "Session"])
def test_a_session_folder_with_a_reserved_module_is_refused(session, tmp_path, capsys, serial):
    folder = tmp_path / "renamed"
    folder.mkdir()
    for suffix in (".csv", ".json"):
        (folder / f"{serial}{suffix}").write_bytes((session / f"SN-2{suffix}").read_bytes())
    (folder / "SN-1.csv").write_bytes((session / "SN-1.csv").read_bytes())
    (folder / "SN-1.json").write_bytes((session / "SN-1.json").read_bytes())
    (folder / SESSION_FILE).write_text(json.dumps({"format": "accel-triad-session/1",
                                                   "modules": ["SN-1.csv", f"{serial}.csv"]}))
    out = tmp_path / "results"
    assert main(["calibrate", str(folder), "--method", "dynamic", "-o", str(out)]) == 2
    assert f"module '{serial}.csv'" in one_line(capsys)
    assert not out.exists()


def test_run_refuses_a_serial_too_long_for_a_file_name_before_connecting(tmp_path, capsys, monkeypatch):
    import triadcal.plugins.manager as manager
    monkeypatch.setattr(manager, "load_plugins", lambda *a, **k: pytest.fail("connected before checking the serial"))
    out = tmp_path / "saved"
    assert main(["run", "--serial", "A" * 300, "--instant", "--out", str(out)]) == 2
    assert "300 characters" in one_line(capsys)
    assert not out.exists()


def test_an_output_name_too_long_for_the_file_system_is_refused_before_any_work(session, tmp_path, capsys):
    name = "r" * 250 + ".json"
    assert main(["calibrate", str(session / "SN-1.csv"), "--method", "dynamic", "-o", str(tmp_path / name)]) == 2
    assert "file name is too long" in one_line(capsys)
