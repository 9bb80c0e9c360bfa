"""The emulators' realistic link: a device clock of its own, latency and jitter, order kept."""
import numpy as np
import pytest

from triadcal.plugins.emulation.rig import EmulatedRig
from triadcal.plugins.emulation.timing import IDEAL, DelayedDelivery, DeviceClock, LinkTiming
from triadcal.plugins.module_serial import protocol as p
from triadcal.plugins.module_serial.emulator import ModuleSerialEmulator

from .conftest import make_config


def test_the_device_clock_runs_at_its_own_rate_from_its_own_start():
    clock = DeviceClock(LinkTiming(clock_error_ppm=80.0, clock_start_s=1000.0))
    assert clock.device_time(100.0) == pytest.approx(1000.0 + 100.0 * (1 + 80e-6), abs=1e-9)
    assert clock.true_time(clock.device_time(np.array([0.0, 55.5]))) == pytest.approx([0.0, 55.5], abs=1e-9)


def test_delivery_never_precedes_stamp_plus_latency_and_keeps_the_order():
    delivery = DelayedDelivery(LinkTiming(latency_ms=5.0, jitter_ms=2.0), np.random.default_rng(1))
    t = np.arange(1000) * 1e-3
    delivery.send(t, list(range(1000)))
    arrivals, got = [], []
    for now in np.arange(0.0, 1.2, 1e-4):
        items = delivery.arrived(now)
        got += items
        arrivals += [now] * len(items)
    assert got == list(range(1000))  # all, in order
    delay = np.asarray(arrivals) - t
    assert delay.min() >= 5e-3
    assert 5e-3 + 1e-3 < delay.mean() < 5e-3 + 4e-3  # the jitter's mean on top, give or take the order's holds


def test_a_dropped_link_loses_what_was_in_flight():
    delivery = DelayedDelivery(LinkTiming(), np.random.default_rng(0))
    delivery.send([0.0, 0.001], ["a", "b"])
    delivery.clear()
    assert delivery.arrived(1.0) == []


def test_an_ideal_link_delivers_at_once():
    delivery = DelayedDelivery(IDEAL, np.random.default_rng(0))
    delivery.send([0.5], ["a"])
    assert delivery.arrived(0.5) == ["a"]


class CapturingLink:
    """A byte link that is always connected and keeps what the emulator writes, with the time."""

    connected, session = True, 1

    def __init__(self):
        self.incoming = b""
        self.written: list[tuple[float, bytes]] = []
        self.now = 0.0

    def read(self) -> bytes:
        data, self.incoming = self.incoming, b""
        return data

    def write(self, data: bytes) -> None:
        self.written.append((self.now, data))

    def close(self) -> None:
        pass


def test_the_module_stamps_on_its_own_clock_and_its_frames_arrive_late():
    timing = LinkTiming(latency_ms=5.0, jitter_ms=2.0, clock_error_ppm=-40.0, clock_start_s=250.0)
    rig = EmulatedRig(make_config(), np.random.default_rng(0))
    link = CapturingLink()
    emulator = ModuleSerialEmulator(rig, link, rate_hz=1000.0, timing=timing, rng=np.random.default_rng(2))
    link.incoming = p.encode_frame(p.START)
    emulator.poll(10.0)  # the stream starts at true time 10 s
    link.written.clear()  # the ACK
    for now in np.arange(10.0, 11.0, 0.005):
        link.now = now
        emulator.poll(now)
    decoder = p.FrameDecoder()
    arrivals, stamps = [], []
    for now, data in link.written:
        for frame in decoder.feed(data):
            stamps.append(p.parse_sample(frame.payload).t_s)
            arrivals.append(now)
    true_taken = DeviceClock(timing).true_time(stamps)
    assert stamps[0] == pytest.approx(250.0 + 10.0 * (1 - 40e-6), abs=1e-6)
    assert np.diff(stamps) == pytest.approx(1e-3, abs=1.01e-6)  # the device's period, on its clock
    assert (np.asarray(arrivals) - true_taken).min() >= 5e-3 - 1e-6
