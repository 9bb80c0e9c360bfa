"""plugins/wire.py: the shared device clock offset, sequence gaps, the stream buffer and the serial link."""
import numpy as np
import pytest
import serial

from triadcal.plugins.api import DeviceContext, DeviceDisconnected, DeviceError, DeviceTimeout, ManualClock
from triadcal.plugins.wire import Replies, SequenceCounter, SerialLink, StreamBuffer, device_time_sync


def test_one_offset_for_every_device_of_a_context():
    clock = ManualClock(1000.0)
    context = DeviceContext(clock=clock)
    stand_sync, module_sync = device_time_sync(context), device_time_sync(context)
    assert stand_sync is module_sync
    assert stand_sync.to_host(12.0) == 1000.0  # the first reading fixes the offset
    clock.advance(5.0)
    assert module_sync.to_host(12.25) == pytest.approx(1000.25)  # the module keeps the stand's offset
    assert device_time_sync(DeviceContext(clock=clock)) is not stand_sync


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
    t, rows, lost = buffer.take(silence_s=1.0)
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
