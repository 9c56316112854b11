"""Every frame of specs/reference/robotiq-modbus.md §3.2 and §3.3, both directions.

Decoding: the wire bytes through `RtuDecoder` (a server's view for requests, a client's for
responses) and `parse_request` / `parse_response` give the values the reference reads out of
them. Encoding: those values give back the exact wire bytes. §3.4's misprinted frames are not
golden vectors; one of them is checked to be rejected.
"""

from __future__ import annotations

from typing import Any

import pytest
from graspio.protocols.errors import ChecksumError, CommandRangeError, FrameError
from graspio.protocols.modbus_pdu import (
    EXCEPTION_CODES,
    ExceptionResponse,
    FunctionCode,
    RegistersResponse,
    encode_request,
    encode_response,
    parse_request,
    parse_response,
)
from graspio.protocols.modbus_rtu import (
    Role,
    RtuDecoder,
    RtuFrame,
    decode_frame,
    encode_frame,
    encode_request_frame,
    encode_response_frame,
)


def _parse(role: Role, pdu: bytes) -> object:
    return parse_request(pdu) if role is Role.REQUESTS else parse_response(pdu)


def test_decodes_to_the_reference_values(golden_frame: Any) -> None:
    decoder = RtuDecoder(golden_frame.role)
    frames = decoder.feed(golden_frame.wire)
    assert frames == [RtuFrame(golden_frame.slave_id, golden_frame.wire[1:-2])]
    assert frames[0].slave_id == 9
    assert _parse(golden_frame.role, frames[0].pdu) == golden_frame.pdu
    assert decoder.buffered == 0
    assert decoder.discarded_bytes == 0


def test_decodes_byte_by_byte(golden_frame: Any) -> None:
    decoder = RtuDecoder(golden_frame.role)
    frames = []
    for i, byte in enumerate(golden_frame.wire):
        got = decoder.feed(bytes((byte,)))
        if i < len(golden_frame.wire) - 1:
            assert got == [], f"a frame came out after only {i + 1} bytes"
        frames += got
    assert [_parse(golden_frame.role, f.pdu) for f in frames] == [golden_frame.pdu]


def test_decode_frame_splits_a_whole_frame(golden_frame: Any) -> None:
    frame = decode_frame(golden_frame.wire)
    assert frame == RtuFrame(9, golden_frame.wire[1:-2])
    assert frame.function == golden_frame.wire[1]


def test_encodes_to_the_exact_wire_bytes(golden_frame: Any) -> None:
    if golden_frame.role is Role.REQUESTS:
        assert encode_request(golden_frame.pdu) == golden_frame.wire[1:-2]
        assert encode_request_frame(9, golden_frame.pdu) == golden_frame.wire
    else:
        assert encode_response(golden_frame.pdu) == golden_frame.wire[1:-2]
        assert encode_response_frame(9, golden_frame.pdu) == golden_frame.wire


@pytest.mark.parametrize("role", [Role.REQUESTS, Role.RESPONSES])
def test_a_whole_session_in_one_stream(role: Role, golden: dict[str, Any]) -> None:
    """One side of the line, all at once: every frame comes out, in order."""
    frames = [f for f in golden.values() if f.role is role]
    stream = b"".join(f.wire for f in frames)
    decoded = RtuDecoder(role).feed(stream)
    assert [_parse(role, f.pdu) for f in decoded] == [f.pdu for f in frames]


def test_misprinted_crc_of_section_3_4_is_rejected(golden: dict[str, Any]) -> None:
    """The 2016 manual's table gives the grasped FC03 frame the CRC F7 8B (§3.4); the bytes are
    right, that CRC is not, so the frame with it must not decode."""
    right = golden["FC03 grasped"].wire
    misprinted = right[:-2] + bytes.fromhex("F7 8B")
    with pytest.raises(ChecksumError):
        decode_frame(misprinted)
    assert RtuDecoder(Role.RESPONSES).feed(misprinted) == []


# A valid FC04 reply (registers 0x0009, 0x8400, 0xC2C2) whose bytes 4..8, "09 84 00 C2 C2",
# pass the CRC as an exception reply of slave 9 to FC04 with code 0. That candidate ends first,
# so before code 0 was refused the client reported "DeviceRejectedError code 0" for it.
CHANCE_EXCEPTION_INSIDE_FC04 = bytes.fromhex("09 04 06 00 09 84 00 C2 C2 23 53")


def test_a_chance_exception_with_code_0_does_not_beat_the_reply_it_sits_in() -> None:
    wire = CHANCE_EXCEPTION_INSIDE_FC04
    assert decode_frame(wire[4:9]) == RtuFrame(9, bytes.fromhex("84 00"))  # the chance match
    for decoder in (RtuDecoder(Role.RESPONSES), RtuDecoder(Role.RESPONSES, slave_ids=(9,))):
        assert decoder.feed(wire) == [RtuFrame(9, wire[1:-2])]
    by_byte = RtuDecoder(Role.RESPONSES)
    frames = [frame for byte in wire for frame in by_byte.feed(bytes((byte,)))]
    assert frames == [RtuFrame(9, wire[1:-2])]
    assert parse_response(frames[0].pdu) == RegistersResponse(
        FunctionCode.READ_INPUT_REGISTERS, (0x0009, 0x8400, 0xC2C2)
    )


@pytest.mark.parametrize("code", [0x00, 0x07, 0x09, 0x0C, 0xFF])
def test_an_exception_code_modbus_does_not_define_is_no_frame(code: int) -> None:
    wire = encode_frame(9, bytes((0x84, code)))
    assert RtuDecoder(Role.RESPONSES).feed(wire) == []
    with pytest.raises(FrameError):
        parse_response(wire[1:-2])
    with pytest.raises(CommandRangeError):
        encode_response(ExceptionResponse(0x04, code))


# Modbus Application Protocol V1.1b3 §7, the table as printed: 07 and 09 are not in it.
SPEC_EXCEPTION_CODES = (0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x0A, 0x0B)


def test_the_exception_codes_are_exactly_those_of_the_spec() -> None:
    assert sorted(EXCEPTION_CODES) == list(SPEC_EXCEPTION_CODES)


@pytest.mark.parametrize("code", SPEC_EXCEPTION_CODES)
def test_every_defined_exception_code_decodes(code: int) -> None:
    wire = encode_response_frame(9, ExceptionResponse(0x04, code))
    assert RtuDecoder(Role.RESPONSES).feed(wire) == [RtuFrame(9, wire[1:-2])]
    assert parse_response(wire[1:-2]) == ExceptionResponse(0x04, code)


def test_a_decoder_told_the_function_hunts_past_replies_to_other_functions() -> None:
    """A client waiting for FC04 skips an exception reply to FC03 (or an FC03 reply), valid or
    not, and takes the FC04 reply after it."""
    other = encode_response_frame(9, ExceptionResponse(0x03, 0x02))
    fc03 = encode_response_frame(9, RegistersResponse(FunctionCode.READ_HOLDING_REGISTERS, (1,)))
    wanted = encode_response_frame(9, RegistersResponse(FunctionCode.READ_INPUT_REGISTERS, (7,)))
    decoder = RtuDecoder(Role.RESPONSES, slave_ids=(9,), functions=(0x04,))
    assert decoder.feed(other + fc03 + wanted) == [RtuFrame(9, wanted[1:-2])]
    own_exception = encode_response_frame(9, ExceptionResponse(0x04, 0x02))
    assert decoder.feed(own_exception) == [RtuFrame(9, own_exception[1:-2])]
    with pytest.raises(CommandRangeError):
        decoder.functions = (0x84,)
