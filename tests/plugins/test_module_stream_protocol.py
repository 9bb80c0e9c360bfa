"""The configurable stream's decoders on bytes: csv, regex and binary frames (sync, checksum,
20-bit packed values), their one-line errors, and Hypothesis fuzzing: the decoders never
raise anything but ProtocolError, and what a board encodes decodes to the same sample."""
import json
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.plugins.api import ProtocolError, SettingsError
from triadcal.plugins.module_stream import plugin as stream_plugin
from triadcal.plugins.module_stream import protocol as p
from triadcal.plugins.module_stream.plugin import SETTINGS
from triadcal.resources import resource_dir


def stream_format(**overrides) -> p.StreamFormat:
    return p.StreamFormat.from_settings(SETTINGS.resolve(overrides))


def adxl355() -> p.StreamFormat:
    profile = json.loads((resource_dir("profiles") / "stream-adxl355.json").read_text())
    return stream_format(**{k: v for k, v in profile["module"]["settings"].items() if k != "url"})


CSV = stream_format()
ADXL355 = adxl355()
FLOATS = stream_format(format="binary", fields="wx,wy,wz", frame="<fff")
REGEX = stream_format(format="regex", pattern=r"X=(?P<wx>\S+) Y=(?P<wy>\S+) Z=(?P<wz>\S+) #(?P<seq>\d+)")


def test_a_csv_line_is_time_and_three_outputs():
    assert p.parse_line(CSV, b"0.005,12,-3.5,1000\r\n") == p.Sample(0.005, None, (12.0, -3.5, 1000.0))
    ms = stream_format(time_unit="ms", fields="_,t,wx,wy,wz", delimiter=" ")
    assert p.parse_line(ms, b"A   250  1 2 3") == p.Sample(0.25, None, (1.0, 2.0, 3.0))


def test_a_bad_line_names_the_line_and_the_field():
    with pytest.raises(ProtocolError, match=r"line '0.1,1,x,3': wy 'x' is not a number"):
        p.parse_line(CSV, b"0.1,1,x,3")
    with pytest.raises(ProtocolError, match=r"line 't,wx,wy,wz': t 't' is not a number"):
        p.parse_line(CSV, b"t,wx,wy,wz")  # a header line
    with pytest.raises(ProtocolError, match="3 fields, expected 4"):
        p.parse_line(CSV, b"1,2,3")
    with pytest.raises(ProtocolError, match="wx is not finite"):
        p.parse_line(CSV, b"1,nan,2,3")


def test_a_regex_line_takes_its_named_groups():
    assert p.parse_line(REGEX, b"X=1.5 Y=-2 Z=980 #17") == p.Sample(None, 17, (1.5, -2.0, 980.0))
    with pytest.raises(ProtocolError, match="does not match the pattern"):
        p.parse_line(REGEX, b"X=1.5 Y=-2")


def test_the_adxl355_frame_carries_20_bit_values_left_justified():
    fmt = adxl355()
    frame = p.encode_frame(fmt, p.Sample(None, 513, (-524288.0, 524287.0, 256000.0)))
    assert fmt.frame_size == len(frame) == 2 + 2 + 9 + 2
    assert frame[:4] == bytes.fromhex("AA 55 02 01")
    assert frame[4:7] == bytes.fromhex("80 00 00") and frame[7:10] == bytes.fromhex("7F FF F0")  # X3 X2 X1<<4
    assert struct.unpack(">H", frame[-2:])[0] == p.crc16_ccitt(frame[2:-2])
    assert p.FrameDecoder(fmt).feed(frame) == [p.Sample(None, 513, (-524288.0, 524287.0, 256000.0))]


def test_the_decoder_resynchronises_and_counts_garbage():
    fmt = adxl355()
    frames = [p.encode_frame(fmt, p.Sample(None, k, (k, -k, 2 * k))) for k in range(4)]
    bad = frames[1][:-1] + bytes((frames[1][-1] ^ 0xFF,))  # a wrong CRC
    decoder = p.FrameDecoder(fmt)
    stream = b"\x00\x13noise" + frames[0] + bad + frames[2] + frames[3]
    samples = [s for k in range(0, len(stream), 5) for s in decoder.feed(stream[k:k + 5])]  # in small chunks
    assert [s.seq for s in samples] == [0, 2, 3]
    assert decoder.garbage == 2  # the noise before the first frame, the frame with the bad CRC


def test_frames_without_sync_align_on_their_checksum():
    fmt = stream_format(format="binary", fields="t,wx,wy,wz", frame="<Ihhh", checksum="crc8", time_unit="us")
    frames = b"".join(p.encode_frame(fmt, p.Sample(k * 1e-3, None, (k, 2, 3))) for k in range(5))
    decoder = p.FrameDecoder(fmt)
    samples = decoder.feed(b"\x07\x07\x07" + frames)
    assert [s.raw[0] for s in samples] == [0, 1, 2, 3, 4] and samples[3].t_s == pytest.approx(3e-3)
    assert decoder.garbage == 1  # one misaligned run


@pytest.mark.parametrize("overrides,message", [
    ({"fields": "t,wx,wy"}, "setting 'fields': no wz; its fields must name wx, wy and wz once each"),
    ({"fields": "t,wx,wy,wz,wx"}, "setting 'fields': wx twice"),
    ({"fields": "t,ax,ay,az"}, "setting 'fields': ax, ay, az unknown"),
    ({"delimiter": ""}, "setting 'delimiter': empty"),
    ({"format": "regex", "pattern": "(?P<wx>"}, "setting 'pattern': not a regular expression"),
    ({"format": "regex", "pattern": "(?P<wx>.*)"}, "setting 'pattern': no wy, wz; its named groups"),
    ({"format": "binary", "frame": "<Q9"}, "setting 'frame' '<Q9': not a struct format"),
    ({"format": "binary", "frame": "<hhh"}, "setting 'frame' '<hhh': 3 values for the 4 fields t,wx,wy,wz"),
    ({"format": "binary", "frame": "<I3s3s3s"}, "setting 'packed_bits': 0; a frame with 3s fields needs 1..24"),
    ({"format": "binary", "frame": "<Ihhh", "sync": "AZ"}, "setting 'sync' 'AZ': not hex bytes"),
])
def test_settings_that_do_not_describe_a_stream_are_one_line(overrides, message):
    with pytest.raises(SettingsError) as raised:
        stream_format(**overrides)
    assert message in str(raised.value) and "\n" not in str(raised.value)


def test_the_registry_names_the_device_whose_settings_do_not_fit():
    from triadcal.plugins.api import DeviceContext
    from triadcal.plugins.manager import load_plugins

    kind = load_plugins(discover=False, extra={"module_stream": stream_plugin}).registry.get("module", "stream")
    with pytest.raises(SettingsError, match=r"^module 'stream': setting 'fields': no wy, wz; "):
        kind.create(DeviceContext(), url="socket://127.0.0.1:9", fields="t,wx")


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=200))
def test_fuzzed_lines_raise_protocol_errors_only(data):
    for fmt in (CSV, REGEX):
        try:
            p.parse_line(fmt, data)
        except ProtocolError:
            pass


@settings(max_examples=100, deadline=None)
@given(st.lists(st.binary(max_size=40), max_size=10))
def test_fuzzed_bytes_never_break_the_frame_decoder(chunks):
    for fmt in (ADXL355, FLOATS):
        decoder = p.FrameDecoder(fmt)
        for chunk in chunks:
            for sample in decoder.feed(chunk):
                assert len(sample.raw) == 3


twenty_bits = st.integers(-(2**19), 2**19 - 1)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 65535), twenty_bits, twenty_bits, twenty_bits), min_size=1, max_size=8),
       st.binary(max_size=8))
def test_adxl355_frames_round_trip_after_any_noise(samples, noise):
    fmt = ADXL355
    sent = [p.Sample(None, seq, (float(x), float(y), float(z))) for seq, x, y, z in samples]
    decoded = p.FrameDecoder(fmt).feed(noise + b"".join(p.encode_frame(fmt, s) for s in sent))
    assert decoded[-len(sent):] == sent  # noise may hold a valid frame by chance, never loses one


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 1e6), st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=3, max_size=3))
def test_csv_lines_round_trip(t, raw):
    sample = p.Sample(t, None, tuple(raw))
    assert p.parse_line(CSV, p.encode_line(CSV, sample)) == sample


IMU_CSV = stream_format(fields="t,wx,wy,wz,temp,gx,gy,gz")
IMU_FRAMES = stream_format(format="binary", fields="seq,wx,wy,wz,temp,gx,gy,gz", frame="<Hhhhfhhh", sync="AA 55",
                           checksum="crc16-ccitt")


def test_a_layout_with_temperature_and_gyro_decodes_them_into_the_sample():
    assert p.parse_line(IMU_CSV, b"0.5,1,2,3,24.25,-0.5,1.5,75\n") == p.Sample(0.5, None, (1.0, 2.0, 3.0), 24.25,
                                                                               (-0.5, 1.5, 75.0))
    regex = stream_format(format="regex", pattern=r"(?P<wx>\S+) (?P<wy>\S+) (?P<wz>\S+) T=(?P<temp>\S+)")
    assert p.parse_line(regex, b"1 2 3 T=-4.5") == p.Sample(None, None, (1.0, 2.0, 3.0), -4.5, None)


def test_a_layout_without_them_leaves_them_none():
    sample = p.parse_line(CSV, b"0.5,1,2,3")
    assert sample.temp_C is None and sample.gyro is None
    frame = p.encode_frame(ADXL355, p.Sample(None, 7, (1.0, 2.0, 3.0), 30.0, (1.0, 2.0, 3.0)))
    assert len(frame) == ADXL355.frame_size  # fields its layout does not name are not sent
    assert p.FrameDecoder(ADXL355).feed(frame) == [p.Sample(None, 7, (1.0, 2.0, 3.0))]


@pytest.mark.parametrize("fields", ["t,wx,wy,wz,gx", "t,wx,wy,wz,gx,gz"])
def test_a_gyro_needs_all_three_fields(fields):
    with pytest.raises(SettingsError, match=r"setting 'fields': gx.* without gy.*; its fields name the gyro's gx, "
                                            r"gy and gz together, or none of them"):
        stream_format(fields=fields)


def test_a_binary_frames_integer_fields_take_the_nearest_count():
    frame = p.encode_frame(IMU_FRAMES, p.Sample(None, 1, (0.6, -0.6, 2.0), 25.0, (2.5, 3.5, -1.4)))
    assert p.FrameDecoder(IMU_FRAMES).feed(frame) == [p.Sample(None, 1, (1.0, -1.0, 2.0), 25.0, (2.0, 4.0, -1.0))]


finite = st.floats(-1e6, 1e6, allow_nan=False)
int16 = st.integers(-32768, 32767)


@settings(max_examples=60, deadline=None)
@given(st.floats(0, 1e6), st.tuples(finite, finite, finite), finite, st.tuples(finite, finite, finite))
def test_csv_lines_with_temperature_and_gyro_round_trip(t, raw, temp, gyro):
    sample = p.Sample(t, None, raw, temp, gyro)
    assert p.parse_line(IMU_CSV, p.encode_line(IMU_CSV, sample)) == sample


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 65535), st.tuples(int16, int16, int16), st.floats(-40, 125, width=32),
       st.tuples(int16, int16, int16), st.binary(max_size=8))
def test_binary_frames_with_temperature_and_gyro_round_trip(seq, raw, temp, gyro, noise):
    sent = p.Sample(None, seq, tuple(map(float, raw)), temp, tuple(map(float, gyro)))
    assert p.FrameDecoder(IMU_FRAMES).feed(noise + p.encode_frame(IMU_FRAMES, sent))[-1:] == [sent]
