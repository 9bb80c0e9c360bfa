"""The `BODY*HH\\n` line framing the serial stand and the serial inclinometer share."""
import pytest
from hypothesis import given
from hypothesis import strategies as st

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.line_framing import MAX_LINE, frame_line, parse_number, unframe_line


def test_checksum_is_the_xor_of_the_body():
    assert frame_line("ID") == b"ID*0D\n"  # 'I' 0x49 ^ 'D' 0x44
    assert unframe_line(b"ID*0D\r\n") == "ID"


@given(st.text(alphabet=st.characters(min_codepoint=0x20, max_codepoint=0x7E), max_size=MAX_LINE - 4))
def test_printable_ascii_bodies_round_trip(body):
    assert unframe_line(frame_line(body)) == body


@pytest.mark.parametrize("line, reason", [(b"ID*0E\n", "0E does not match 0D"), (b"ID\n", "no '\\*HH' checksum"),
                                          (b"I\xffD*0D\n", "not ASCII"), (b"I\tD*04\n", "control characters"),
                                          (b"A" * (MAX_LINE + 1), f"longer than {MAX_LINE}")])
def test_a_malformed_line_raises_protocol_error_naming_the_defect(line, reason):
    with pytest.raises(ProtocolError, match=reason):
        unframe_line(line)


def test_numbers_must_be_finite_and_the_error_names_the_field():
    assert parse_number("-1.5e3", "rate") == -1500.0
    with pytest.raises(ProtocolError, match="rate: not a number: 'fast'"):
        parse_number("fast", "rate")
    with pytest.raises(ProtocolError, match="rate: not finite: 'nan'"):
        parse_number("nan", "rate")
