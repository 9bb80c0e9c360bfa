"""The module's binary frames on bytes: round trips, CRC, resynchronisation, random input."""
import binascii

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.module_serial import protocol as p


def test_crc_is_ccitt_false():
    assert p.crc16(b"123456789") == 0x29B1  # the catalogue's check value of CRC-16/CCITT-FALSE
    frame = p.encode_frame(p.START)
    assert frame == b"\xa5\x5a\x10\x00" + binascii.crc_hqx(b"\x10\x00", 0xFFFF).to_bytes(2, "little")


def test_sample_info_ack_and_rate_round_trip():
    frames = p.decode_frames(p.encode_sample(7, 1.234567, (-5, 1_800_000, 2**31 - 1))
                             + p.encode_info(200.0, 1000, "EMU") + p.encode_ack(p.START, 3)
                             + p.encode_set_rate(512.5)).frames
    assert [f.type for f in frames] == [p.SAMPLE, p.INFO, p.ACK, p.SET_RATE]
    assert p.parse_sample(frames[0].payload) == p.Sample(7, 1.234567, (-5, 1_800_000, 2**31 - 1))
    assert p.parse_info(frames[1].payload) == p.Info(200.0, 1000, "EMU")
    assert p.parse_ack(frames[2].payload) == (p.START, 3)
    assert p.parse_set_rate(frames[3].payload) == 512.5


def samples(n, start=0):
    return [p.encode_sample(k, k / 100, (k, -k, 2 * k)) for k in range(start, start + n)]


def test_a_bad_crc_is_counted_and_the_decoder_resynchronises():
    good = samples(5)
    bad = bytearray(good[2])
    bad[10] ^= 0x40
    decoded = p.decode_frames(b"\x00\xa5junk" + good[0] + good[1] + bytes(bad) + good[3] + good[4])
    assert [p.parse_sample(f.payload).seq for f in decoded.frames] == [0, 1, 3, 4]
    assert decoded.corrupt == 1
    assert decoded.skipped == 6 + len(bad) - 1  # the junk, and the damaged frame after its first byte
    assert decoded.rest == b""


def test_an_impossible_length_is_corrupt_and_skipped():
    decoded = p.decode_frames(b"\xa5\x5a\x01\xff" + samples(1)[0])
    assert decoded.corrupt == 1 and len(decoded.frames) == 1


def test_chunked_stream_gives_the_same_frames():
    stream = b"".join(samples(20))
    decoder = p.FrameDecoder()
    frames = []
    for i in range(0, len(stream), 7):
        frames += decoder.feed(stream[i:i + 7])
    assert frames == p.decode_frames(stream).frames and len(frames) == 20
    assert decoder.corrupt == 0


@pytest.mark.parametrize("parse, payload, reason", [(p.parse_sample, b"\x00" * 23, "24"),
                                                    (p.parse_info, b"\x00" * 8, "positive"),
                                                    (p.parse_info, b"\x01\x00\x00\x00\x01\x00\x00\x00\xff", "ASCII"),
                                                    (p.parse_set_rate, b"\x00" * 4, "positive")])
def test_bad_payloads_raise_protocol_error(parse, payload, reason):
    with pytest.raises(ProtocolError, match=reason):
        parse(payload)


# --- random input: only ProtocolError, never a hang ---

@settings(max_examples=400, deadline=200)
@given(st.binary(max_size=600))
def test_random_bytes_never_raise_and_keep_at_most_one_frame(data):
    decoded = p.decode_frames(data)
    assert len(decoded.rest) < p.MAX_FRAME
    assert decoded.skipped + sum(p.HEADER + len(f.payload) + 2 for f in decoded.frames) <= len(data)
    for frame in decoded.frames:
        for parse in (p.parse_sample, p.parse_info, p.parse_ack, p.parse_set_rate):
            try:
                parse(frame.payload)
            except ProtocolError:
                pass


@settings(max_examples=200, deadline=200)
@given(st.lists(st.binary(max_size=40), max_size=20), st.integers(0, 9))
def test_garbage_between_frames_loses_no_good_frame(garbage, seed):
    good = samples(len(garbage), start=seed)
    stream = b"".join(g.replace(p.SYNC, b"") + f for g, f in zip(garbage, good))
    decoder = p.FrameDecoder()
    frames = [f for i in range(0, len(stream), 13) for f in decoder.feed(stream[i:i + 13])]
    assert [p.parse_sample(f.payload).seq for f in frames if f.type == p.SAMPLE] == \
        list(range(seed, seed + len(good)))


@settings(max_examples=300, deadline=200)
@given(st.binary(max_size=80))
def test_payload_parsers_raise_only_protocol_error(payload):
    for parse in (p.parse_sample, p.parse_info, p.parse_ack, p.parse_set_rate):
        try:
            parse(payload)
        except ProtocolError:
            pass
