"""The line protocol as pure functions on bytes: what the emulator writes, the driver reads
back; a corrupt line is a ProtocolError that names the problem."""
import pytest

from triadcal.plugins.api import ProtocolError
from triadcal_example import protocol as p


def test_a_sample_line_round_trips_with_the_sequence_wrapped():
    line = p.encode_sample(65536 + 7, 1.25, (32000, -15, 0))
    assert line == b"7,1250000,32000,-15,0\n"
    assert p.parse_line(line[:-1]) == p.Sample(7, 1.25, (32000, -15, 0))


def test_replies_name_the_command_they_answer():
    assert p.parse_line(p.encode_ok("START")[:-1]) == p.Reply("START", True)
    assert p.parse_line(p.encode_err("MOVE", "unknown command")[:-1]) == p.Reply("MOVE", False, "unknown command")
    info = p.parse_line(p.encode_info(200.0, "EXAMPLE-3X")[:-1])
    assert info.command == "INFO" and p.parse_info(info.text) == p.Info(200.0, "EXAMPLE-3X")


def test_lines_split_across_chunks_are_joined():
    lines, rest = p.split_lines(b"1,2", b"0,3,4,5\n2,30")
    assert (lines, rest) == ([b"1,20,3,4,5"], b"2,30")
    assert p.split_lines(rest, b",6,7,8\n") == ([b"2,30,6,7,8"], b"")


@pytest.mark.parametrize("line,problem", [
    (b"12,1000,5,-3", r"sample line '12,1000,5,-3' has 4 fields, expected 5 \(seq,t_us,wx,wy,wz\)"),
    (b"12,1000,5,x,3", r"sample line '12,1000,5,x,3': wy 'x' is not an integer"),
    (b"70000,1000,1,2,3", r"seq 70000 is outside 0..65535"),
    (b"1,-5,1,2,3", r"t_us -5 is negative"),
    (b"1,10\xff0,1,2,3", r"line b'1,10\\xff0,1,2,3' is not ASCII"),
    (b"HELLO", r"line 'HELLO' is neither a sample nor a reply"),
    (b"OK MOVE", r"line 'OK MOVE' is neither a sample nor a reply"),
    (b"INFO", r"line 'INFO' is neither a sample nor a reply"),  # a command echoed back, not INFO's answer
])
def test_a_corrupt_line_is_a_protocol_error_naming_the_problem(line, problem):
    with pytest.raises(ProtocolError, match=problem):
        p.parse_line(line)


def test_a_line_without_an_end_is_a_protocol_error():
    with pytest.raises(ProtocolError, match=f"{p.MAX_LINE + 1} bytes without an end of line"):
        p.split_lines(b"", b"1" * (p.MAX_LINE + 1))


@pytest.mark.parametrize("text", ["fast EXAMPLE-3X", "0 EXAMPLE-3X", "nan EXAMPLE-3X"])
def test_info_needs_a_positive_sample_rate(text):
    with pytest.raises(ProtocolError, match="the sample rate"):
        p.parse_info(text)
