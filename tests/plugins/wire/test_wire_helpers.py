"""plugins/wire.py: the shared device clock offset, sequence gaps and the stream buffer."""
import time

import numpy as np
import pytest

from plugins.api import DeviceContext, DeviceDisconnected, DeviceError, DeviceTimeout, ManualClock
from plugins.wire import DeviceTimeSync, Replies, SequenceCounter, StreamBuffer, device_time_sync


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
    buffer = StreamBuffer(3, "dev")
    assert buffer.take(silence_s=0.0)[0].shape == (0,)  # not expecting: no timeout
    buffer.expect(True)
    time.sleep(0.02)  # real time is what the watchdog measures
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
