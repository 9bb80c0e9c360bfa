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


def test_pty_links_and_serial_ports_take_one_flag_with_several_paths_or_the_flag_repeated():
    from triadcal.app.cli import build_parser
    parse = build_parser().parse_args
    devices = ["emulate", "stand-serial", "module-serial"]
    once = parse([*devices, "--pty-link", "/tmp/ttyA", "/tmp/ttyB", "--serial-port", "/dev/pts/7", "/dev/pts/9"])
    twice = parse([*devices, "--pty-link", "/tmp/ttyA", "--pty-link", "/tmp/ttyB",
                   "--serial-port", "/dev/pts/7", "--serial-port", "/dev/pts/9"])
    assert once.pty_link == twice.pty_link == ["/tmp/ttyA", "/tmp/ttyB"]
    assert once.serial_port == twice.serial_port == ["/dev/pts/7", "/dev/pts/9"]
    assert once.devices == devices[1:]


def test_the_canopen_inclinometer_and_the_mavlink_vehicle_are_served(capsys):
    import threading
    import uuid

    from triadcal.plugins.can_bus import open_bus
    from triadcal.plugins.level_canopen.driver import CanopenLevel

    channel = f"triadcal-{uuid.uuid4().hex[:8]}"
    ready, result = threading.Event(), {}

    def serve():
        result["rc"] = main(["emulate", "level-canopen", "module-mavlink", "--link", "udp", "--can-interface",
                             "virtual", "--can-channel", channel, "--time-scale", "10", "--serve-s", "2"])

    thread = threading.Thread(target=serve)
    thread.start()
    try:
        for _ in range(500):
            if "ready" in (out := capsys.readouterr().out):
                ready.set()
                break
            thread.join(0.01)
        assert ready.is_set(), "the emulator did not start"
        reading = CanopenLevel(lambda: open_bus("virtual", channel), settle_s=0.2).read_level()
        assert abs(reading.delta_psi_minus_delta_lambda2_arcmin - 30.0) < 4 * reading.sigma_arcmin  # table4-exp1's
    finally:
        thread.join()
    assert result["rc"] == 0 and re.search(r"module-mavlink udpout:127\.0\.0\.1:\d+", out)
    assert "level-canopen node 0x30" in out
    assert main(["emulate", "module-serial", "--link", "udp"]) == 2
    assert "module-serial speaks over a pty, tcp or a serial port, not udp" in capsys.readouterr().err
