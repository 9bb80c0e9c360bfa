"""plugins/wire.py: each device's clock map, sequence gaps, the stream buffer and the serial link."""
import numpy as np
import pytest
import serial

from triadcal.plugins.api import DeviceDisconnected, DeviceError, DeviceTimeout, ManualClock
from triadcal.plugins.wire import DeviceTimeSync, Replies, SequenceCounter, SerialLink, StreamBuffer


def test_the_map_changes_only_as_a_window_of_device_time_closes():
    clock = ManualClock(1000.0)
    sync = DeviceTimeSync(clock)
    assert sync.stamp(12.0) == (1000.0, 1000.0)  # the first reading: host time and receive time
    clock.advance(0.24)  # this one came 10 ms faster than the first, in the same window
    assert sync.stamp(12.25)[0] == pytest.approx(1000.25)  # the first reading's offset, kept
    clock.advance(1.0)
    assert sync.stamp(13.25)[0] == pytest.approx(1001.24)  # the window closed: its fastest arrival's


def test_the_live_map_learns_the_rate_of_a_drifting_clock():
    clock = ManualClock(0.0)
    sync = DeviceTimeSync(clock)
    rng = np.random.default_rng(4)
    for t_host in np.arange(0.0, 60.0, 0.01):  # a device 100 ppm fast, 5 ms plus jitter late
        clock.advance(t_host + 0.005 + rng.exponential(0.002) - clock.now())
        t_host_mapped, _ = sync.stamp(500.0 + t_host * (1 + 100e-6))
    assert t_host_mapped == pytest.approx(t_host + 0.005, abs=1e-4)


def test_the_buffer_keeps_raw_stamps_beside_the_host_time():
    buffer = StreamBuffer(1, "dev")
    sync = DeviceTimeSync(ManualClock(7.0))
    buffer.append_stamped(sync, 3.0, [1.0])
    buffer.append(8.0, [2.0])  # no clock of its own: the host time is both
    taken = buffer.take(1.0)
    assert taken.t.tolist() == [7.0, 8.0]
    assert taken.t_device.tolist() == [3.0, 8.0] and taken.t_received.tolist() == [7.0, 8.0]


@pytest.mark.parametrize("modulus", [2**16, 2**32])
def test_sequence_gaps_are_counted_across_the_wrap(modulus):
    counter = SequenceCounter(modulus)
    seqs = [modulus - 3, modulus - 2, 1, 2, 2, 0, 5]  # a gap over the wrap, a repeat, an old one, a gap
    assert [counter.feed(s % modulus) for s in seqs] == [0, 0, 2, 0, None, None, 2]
    assert counter.index == 8  # the running index: 5 is 8 samples after modulus - 3


def test_the_buffer_hands_over_everything_before_its_error():
    buffer = StreamBuffer(2, "dev")
    buffer.append(1.0, (0.1, 0.2))
    buffer.append(2.0, (0.3, 0.4), lost=3)
    buffer.fail(DeviceDisconnected("dev: gone"))
    buffer.append(3.0, (0.5, 0.6))  # after the error: not kept
    t, rows, lost, _, _ = buffer.take(silence_s=1.0)
    np.testing.assert_array_equal(t, [1.0, 2.0])
    assert rows.shape == (2, 2) and lost == 3
    with pytest.raises(DeviceDisconnected, match="dev: gone"):
        buffer.take(silence_s=1.0)
    buffer.clear_error()  # a lost link stays lost
    with pytest.raises(DeviceDisconnected):
        buffer.take(silence_s=1.0)


def test_silence_while_expecting_data_is_a_timeout_and_a_cleared_fault_resumes():
    now = [100.0]
    buffer = StreamBuffer(3, "dev", watchdog_clock=lambda: now[0])
    assert buffer.take(silence_s=0.0)[0].shape == (0,)  # not expecting: no timeout
    buffer.expect(True)
    assert buffer.take(silence_s=0.01)[0].shape == (0,)  # silent, but not for long yet
    now[0] += 0.02
    with pytest.raises(DeviceTimeout, match="dev: nothing received for 0.01 s"):
        buffer.take(silence_s=0.01)
    buffer.clear_error()
    buffer.append(1.0, (1, 2, 3))
    assert buffer.take(silence_s=10.0)[1].tolist() == [[1.0, 2.0, 3.0]]


def test_replies_skip_what_does_not_match_and_raise_a_link_error():
    replies = Replies(keep=2)
    for r in ("a", "b", "c"):  # nobody waits: the oldest makes room, the reader never blocks
        replies.put(r)
    assert replies.wait(lambda r: r == "c", 0.1, "x") == "c"
    replies.put(DeviceError("dev: link gone"))
    with pytest.raises(DeviceError, match="link gone"):
        replies.wait(lambda r: True, 0.1, "x")
    with pytest.raises(DeviceTimeout, match="x: no reply within 0.05 s"):
        replies.wait(lambda r: True, 0.05, "x")


class EchoPort:
    """A loop:// port (what is written comes back) that can be unplugged."""

    def __init__(self, *_):
        self.port, self.unplugged = serial.serial_for_url("loop://", timeout=0.02), False

    def read(self, size):
        if self.unplugged:
            raise serial.SerialException("device reports readiness to read but returned no data")
        return self.port.read(size)

    def write(self, data):
        return self.port.write(data)

    def close(self):
        self.port.close()


def test_a_serial_link_waits_for_its_reply_and_a_lost_link_fails_the_stream_and_the_wait():
    stream, ports = StreamBuffer(1, "dev"), []
    link = SerialLink("loop://", 9600, "dev", lambda data: link.replies.put(data), stream,
                      open_port=lambda *a: ports.append(EchoPort()) or ports[-1])
    with pytest.raises(DeviceDisconnected, match="dev: not open"):
        link.exchange(b"PING", lambda r: True, "PING", 0.5)
    link.open()
    try:
        assert link.is_open
        assert link.exchange(b"PING", lambda r: r == b"PING", "PING", 2.0) == b"PING"  # the echo is the reply
        with pytest.raises(DeviceTimeout, match="dev PONG: no reply within 0.1 s"):
            link.exchange(b"PING", lambda r: r == b"PONG", "PONG", 0.1)
        with pytest.raises(DeviceError, match="refused first"):
            link.exchange(b"PING", lambda r: True, "PING", 0.5, refuse=DeviceError("refused first"))
        ports[-1].unplugged = True
        with pytest.raises(DeviceDisconnected, match="dev: the link to loop:// is gone"):
            link.exchange(b"PING", lambda r: False, "PING", 2.0)
        assert isinstance(stream.error, DeviceDisconnected)
    finally:
        link.close()
    assert not link.is_open


def test_a_map_that_moved_back_is_slewed_in_never_stepped():
    clock = ManualClock(1000.2)  # the first reading came 200 ms late
    sync = DeviceTimeSync(clock)
    hosts = [sync.stamp(0.0)[0]]
    for t_device in np.arange(0.01, 3.0, 0.01):
        clock.advance(t_device + 1000.0 - clock.now())  # the rest on time
        hosts.append(sync.stamp(t_device)[0])
    assert np.diff(hosts).min() >= 0.5 * 0.01 - 1e-12  # at worst half the device's pace
    assert hosts[-1] == pytest.approx(1000.0 + 2.99)  # caught up with the map


def test_an_infinite_window_keeps_the_first_offset():
    clock = ManualClock(50.0)
    sync = DeviceTimeSync(clock, window_s=np.inf)
    sync.stamp(0.0)
    clock.advance(-1.0)  # later readings all arrive faster
    assert sync.stamp(100.0)[0] == 150.0
