"""The serial inclinometer: protocol on bytes, driver against the emulator (in memory and over TCP)."""
from __future__ import annotations

import socket
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.estimator.model import ARCMIN, DEG, StandErrors
from triadcal.plugins.api import DeviceContext, DeviceError, DeviceTimeout, ProtocolError, SettingsError
from triadcal.plugins.level_serial import protocol as p
from triadcal.plugins.level_serial.driver import SETTINGS, SerialLevel
from triadcal.plugins.level_serial.emulator import InclinometerEmulator
from triadcal.plugins.line_framing import frame_line
from triadcal.plugins.wire import open_serial_url


class MemoryPort:
    """A port whose replies come from the emulator, each handed out in two pieces."""

    def __init__(self, emulator, silent=False):
        self.emulator, self.silent = emulator, silent
        self.pending: list[bytes] = []
        self.closed = False

    def write(self, data: bytes) -> int:
        if not self.silent:
            reply = self.emulator.reply(data)
            self.pending += [reply[:5], reply[5:]]
        return len(data)

    def read_until(self, terminator=b"\n") -> bytes:
        return self.pending.pop(0) if self.pending else b""

    def close(self) -> None:
        self.closed = True


def level(port, **overrides):
    return SerialLevel(SETTINGS.resolve({"url": "memory", **overrides}), DeviceContext(), open_port=lambda *a: port)


def test_reading_is_the_truths_dpsi_minus_dlambda2_within_its_sigma():
    stand = StandErrors(dpsi=12 * ARCMIN, dlambda2=-3 * ARCMIN)
    emulator = InclinometerEmulator(0.002, stand.level_check / DEG, noise_deg=0.005, rng=np.random.default_rng(1))
    port = MemoryPort(emulator)
    device = level(port, samples=50, sigma_arcmin=0.05)
    reading = device.read_level()
    scatter = 60 * 0.005 / np.sqrt(50)
    assert reading.sigma_arcmin == pytest.approx(np.hypot(0.05, scatter), rel=0.2)
    assert abs(reading.delta_psi_minus_delta_lambda2_arcmin - 15.0) < 4 * reading.sigma_arcmin
    assert port.closed and device.info.model == "EMU-INCL" and device.info.serial_number == "0001"


def test_mounting_sign_axis_and_zero():
    emulator = InclinometerEmulator(0.5, 0.1, noise_deg=0.0, rng=np.random.default_rng(0))
    reading = level(MemoryPort(emulator), axis="x", sign=-1, zero_arcmin=2.0, samples=1).read_level()
    assert reading.delta_psi_minus_delta_lambda2_arcmin == pytest.approx(-30.0 - 2.0)


def test_device_errors_and_silence_are_clear():
    emulator = InclinometerEmulator(0.0, 0.0, 0.0, np.random.default_rng(0))
    emulator.settled = False
    with pytest.raises(DeviceError, match="inclinometer: RD refused: E30 not settled"):
        level(MemoryPort(emulator)).read_level()
    with pytest.raises(DeviceTimeout, match="level-serial: no reply to ID within 0.05 s"):
        level(MemoryPort(emulator, silent=True), timeout_s=0.05).read_level()
    with pytest.raises(SettingsError, match="setting 'axis' = 'z': not allowed; it takes one of x, y"):
        SETTINGS.resolve({"axis": "z"})


def test_over_a_real_tcp_byte_stream():
    emulator = InclinometerEmulator(0.0, -0.25, 0.0, np.random.default_rng(0))
    server = socket.create_server(("127.0.0.1", 0))

    def serve():
        conn, _ = server.accept()
        with conn, conn.makefile("rb") as lines:
            for line in lines:
                conn.sendall(emulator.reply(line))

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    url = f"socket://127.0.0.1:{server.getsockname()[1]}"
    device = SerialLevel(SETTINGS.resolve({"url": url, "samples": 3}), DeviceContext(), open_port=open_serial_url)
    assert device.read_level().delta_psi_minus_delta_lambda2_arcmin == pytest.approx(-15.0)
    thread.join(timeout=5)
    server.close()


def test_frames_round_trip():
    tilt = p.Tilt(-1.23456, 0.5, 21.0)
    assert p.parse_tilt(p.encode_tilt(tilt)) == tilt
    assert p.parse_reply(p.encode_identity("M", "S", "F"), "ID") == {"model": "M", "serial": "S", "fw": "F"}
    with pytest.raises(ProtocolError, match="checksum"):
        p.parse_tilt(p.encode_tilt(tilt).replace(b"x=-", b"x=+"))
    with pytest.raises(ProtocolError, match="expected a reply to RD"):
        p.parse_tilt(p.encode_identity("M", "S", "F"))


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.binary(max_size=200),
                 st.builds(lambda body: p.encode_query(body), st.text(alphabet=st.characters(min_codepoint=32,
                                                                                            max_codepoint=126,
                                                                                            exclude_characters="*"),
                                                                      max_size=80)),
                 st.builds(lambda tokens: frame_line("OK RD " + " ".join(tokens)),
                           st.lists(st.sampled_from(["x=1", "y=-2.5", "t=20", "x=nan", "y=", "=", "x", "t=1e999",
                                                     "x=0x1", "y=+0.5"]), max_size=5))))
def test_random_bytes_raise_only_the_documented_errors(data):  # and never hang: pure functions
    for parse in (p.parse_tilt, lambda line: p.parse_reply(line, "ID"), p.parse_command):
        try:
            parse(data)
        except (ProtocolError, DeviceError):
            pass
