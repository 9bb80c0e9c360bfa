"""A session folder opened and saved without Qt: its session.json opens it too, and Save into
the session folder itself leaves every input as it was."""
from triadcal.app.cli import main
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
