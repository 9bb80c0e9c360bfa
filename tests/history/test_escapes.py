"""Stored text is data: a serial, operator, stand or station with terminal escapes or bidi overrides is
printed escaped by every `triadcal history` output, never raw."""
import json

from triadcal.app.cli import main
from triadcal.app.history import HistoryStore
from triadcal.app.history.shown import shown
from triadcal.estimator.calfile import CalibrationFile, CalibrationRecord

SERIAL = "SN\x1b[2J\x1b]0;pwned\x07-1"
RAW = ("\x1b", "\x07", "\u202e", "\x9b")


def test_shown_escapes_control_characters_and_keeps_the_rest():
    assert shown("SN-1 é µ") == "SN-1 é µ"
    assert shown("a\x1b[2Jb\u202ec\x9bd\te") == "a\\x1b[2Jb\\u202ec\\x9bd\\te"


def test_every_history_output_prints_stored_text_escaped(history_db, module, tmp_path, capsys):
    cal = module.calibration(0, serial=SERIAL)
    hostile = CalibrationFile(cal.result, CalibrationRecord(SERIAL, "op\x9b31m", "stand\u202e", cal.record.date_utc,
                                                            "0.1.0\x1b[0m"))
    path = hostile.save(tmp_path / "cal.json")
    with HistoryStore(history_db, station="st\x1b[5m") as store:
        store.add(module.calibration(1, serial=SERIAL))
    for argv in (["--add", str(path)], [], [SERIAL], [SERIAL, "--param", "K_x"], ["--latest", SERIAL],
                 ["--latest", SERIAL, "--format", "firmware"]):
        assert main(["history", *argv, "--db", history_db]) == 0, argv
        out = capsys.readouterr().out
        assert shown(SERIAL) in out or json.dumps(SERIAL)[1:-1] in out, argv  # as text, or as JSON writes it
        assert not any(c in out for c in RAW), argv
    assert main(["history", SERIAL, "--db", history_db]) == 0
    out = capsys.readouterr().out
    assert "op\\x9b31m" in out and "stand\\u202e" in out and "st\\x1b[5m" in out and "0.1.0\\x1b" in out
