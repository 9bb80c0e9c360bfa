"""`triadcal emulate`: addresses on stdout, one-line errors with exit status 2."""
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
