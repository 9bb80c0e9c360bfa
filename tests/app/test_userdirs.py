"""The per-user folders: a $TRIADCAL_HOME that cannot hold folders is one line naming it, never a traceback."""
import pytest

from triadcal.app import userdirs
from triadcal.app.cli import main

FOLDERS = [userdirs.data_dir, userdirs.history_db_path, userdirs.offline_queue_dir, userdirs.recordings_dir,
           userdirs.sessions_dir, userdirs.logs_dir, userdirs.gui_settings_path]


@pytest.fixture(params=["home", "home/below"])
def home_on_a_file(request, tmp_path, monkeypatch):
    (tmp_path / "home").write_text("not a folder")
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / request.param))
    return tmp_path / request.param


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda f: f.__name__)
def test_every_per_user_folder_refuses_a_home_on_a_file(home_on_a_file, folder):
    with pytest.raises(userdirs.UserDirError, match=rf"^TRIADCAL_HOME={home_on_a_file}: .*is a file") as caught:
        folder()
    assert "point TRIADCAL_HOME at a folder" in str(caught.value)


def test_a_home_not_made_yet_is_fine(tmp_path, monkeypatch):
    monkeypatch.setenv("TRIADCAL_HOME", str(tmp_path / "new" / "home"))
    assert userdirs.history_db_path() == tmp_path / "new" / "home" / "history.sqlite"


@pytest.mark.parametrize("argv", [["history"], ["history", "--help"]])
def test_the_command_line_says_it_in_one_line(home_on_a_file, argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"TRIADCAL_HOME={home_on_a_file}" in err
