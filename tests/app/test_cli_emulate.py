"""`triadcal emulate`: addresses on stdout, one-line errors with exit status 2."""
import os
import re

from triadcal.app.cli import main
from triadcal.plugins.stand_serial.driver import SerialStand


def test_serves_the_devices_and_prints_where(capsys):
    assert main(["emulate", "stand-serial", "module-serial", "--link", "tcp", "--serve-s", "0.05"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == "ready"
    assert re.fullmatch(r"stand-serial socket://127\.0\.0\.1:\d+", lines[0])
    assert re.fullmatch(r"module-serial socket://127\.0\.0\.1:\d+", lines[1])


def test_a_pty_address_is_a_serial_port_the_driver_opens(capsys, tmp_path):
    import threading

    done = threading.Event()
    result = {}

    def serve():
        result["rc"] = main(["emulate", "stand-serial", "--pty-link", str(tmp_path / "ttyStand"), "--serve-s", "1"])
        done.set()

    thread = threading.Thread(target=serve)
    thread.start()
    try:
        link = tmp_path / "ttyStand"
        for _ in range(300):
            if link.exists():
                break
            done.wait(0.01)
        stand = SerialStand(str(link), timeout_s=1.0)
        stand.open()
        assert stand.info.model == "EMU-2AX"
        stand.close()
    finally:
        thread.join()
    assert result["rc"] == 0 and not link.exists()  # the symlink goes with the emulator


def test_errors_are_one_line_with_status_2(capsys):
    assert main(["emulate", "stand-serial", "stand-can"]) == 2
    assert capsys.readouterr().err.strip() == "triadcal emulate: error: name each device once, and at most one stand"
    assert main(["emulate", "stand-can", "--can-interface", "nope", "--serve-s", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot open CAN interface 'nope'" in err[0]
    assert main(["emulate", "module-serial", "--lambda1-range", "10", "-10"]) == 2
    assert "--lambda1-range: LO must be below HI" in capsys.readouterr().err


def test_a_pty_link_never_replaces_a_file_and_only_its_own_link_is_removed(capsys, tmp_path):
    from triadcal.plugins.emulation.links import PtyLink

    precious = tmp_path / "notes.txt"
    precious.write_text("keep me")
    assert main(["emulate", "stand-serial", "--pty-link", str(precious), "--serve-s", "0"]) == 2
    assert "exists and is not a link to a pty" in capsys.readouterr().err
    assert precious.read_text() == "keep me"
    stale = tmp_path / "ttyStale"
    stale.symlink_to("/dev/pts/999")  # left by an emulator that was killed: replaced
    link = PtyLink(stale)
    assert os.readlink(stale) == link.path
    os.unlink(stale)
    stale.symlink_to(precious)  # someone else's link made meanwhile: not ours to remove
    link.close()
    assert stale.is_symlink() and precious.read_text() == "keep me"
