"""What the CANopen devices share of CiA 301: node ids and EMCY codes in words; random bytes
never raise anything but ProtocolError."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from triadcal.plugins.api import ProtocolError
from triadcal.plugins.canopen_protocol import Emergency, check_node, decode_emcy, emcy_text, encode_emcy


def test_emcy_codes_are_named_by_the_most_specific_entry():
    emcy = decode_emcy(encode_emcy(0x8611, 0x21))
    assert (emcy.code, emcy.register) == (0x8611, 0x21)
    assert emcy.text() == "EMCY 0x8611 following error (error register 0x21)"
    assert emcy_text(0x5442) == "positive limit switch"
    assert emcy_text(0x8131) == "life guard or heartbeat error"  # its 0xXXX0 class
    assert emcy_text(0x4321) == "temperature"  # its 0xX000 class
    assert Emergency(0xA123, 0x80, b"").text() == "EMCY 0xA123 unknown error (error register 0x80)"
    with pytest.raises(ProtocolError, match="EMCY frame has 3 data bytes"):
        decode_emcy(b"\x11\x86\x01")


def test_node_ids_are_1_to_127():
    assert check_node(127) == 127
    for node in (0, 128):
        with pytest.raises(ValueError, match=f"CANopen node id must be 1..127, got {node}"):
            check_node(node)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=12))
def test_random_bytes_are_decoded_or_refused_with_a_protocol_error(data):
    try:
        emcy = decode_emcy(data)
    except ProtocolError:
        return
    assert emcy.data == data[3:]
