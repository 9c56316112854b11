"""Properties of the Modbus RTU codec (specs/reference/reliability.md §4.4).

1. Round trips for every PDU type and slave ids 0..247; encoding either refuses a value with
   CommandRangeError or round-trips it.
2. Chunking invariance: the same frames for any split of the byte stream.
3. Totality: any bytes raise nothing but graspio errors, and the decoder never holds more than
   one RTU frame (256 bytes).
4. Resync: a valid frame after garbage is found; two frames after garbage are both found.
   Garbage leans toward what looks like a frame header (a slave id, a function code and a large
   byte count, the case that stalled pymodbus), truncated frames and corrupted frames.
5. Corrupted frames (bit flips) are rejected; whatever else a corrupted stream yields parses
   cleanly or raises a graspio error.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import pytest
from graspio.protocols.crc import crc16_modbus, crc16_modbus_bytes
from graspio.protocols.errors import ChecksumError, CommandRangeError, GraspioError
from graspio.protocols.modbus_pdu import (
    EXCEPTION_CODES,
    ExceptionResponse,
    FunctionCode,
    ReadRegisters,
    ReadWriteRegisters,
    RegistersResponse,
    WriteMultipleRegisters,
    WriteMultipleResponse,
    WriteSingleRegister,
    encode_request,
    encode_response,
    parse_request,
    parse_response,
)
from graspio.protocols.modbus_rtu import (
    MAX_ADU_BYTES,
    Role,
    RtuDecoder,
    RtuFrame,
    decode_frame,
    encode_request_frame,
    encode_response_frame,
)
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

FC03 = FunctionCode.READ_HOLDING_REGISTERS
FC04 = FunctionCode.READ_INPUT_REGISTERS
FC23 = FunctionCode.READ_WRITE_MULTIPLE_REGISTERS

PROPERTY = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])

slave_ids = st.integers(0, 247)
u16 = st.integers(0, 0xFFFF)


def _words(low: int, high: int) -> st.SearchStrategy[tuple[int, ...]]:
    return st.lists(u16, min_size=low, max_size=high).map(tuple)


requests = st.one_of(
    st.builds(ReadRegisters, st.sampled_from([FC03, FC04]), u16, st.integers(1, 125)),
    st.builds(WriteSingleRegister, u16, u16),
    st.builds(WriteMultipleRegisters, u16, _words(1, 123)),
    st.builds(ReadWriteRegisters, u16, st.integers(1, 125), u16, _words(1, 121)),
)
responses = st.one_of(
    st.builds(RegistersResponse, st.sampled_from([FC03, FC04, FC23]), _words(1, 125)),
    st.builds(WriteSingleRegister, u16, u16),
    st.builds(WriteMultipleResponse, u16, st.integers(1, 123)),
    st.builds(ExceptionResponse, st.integers(1, 0x7F), st.sampled_from(sorted(EXCEPTION_CODES))),
)
PDUS = {Role.REQUESTS: requests, Role.RESPONSES: responses}
ENCODE: dict[Role, Callable[[int, object], bytes]] = {
    Role.REQUESTS: encode_request_frame,  # type: ignore[dict-item]
    Role.RESPONSES: encode_response_frame,  # type: ignore[dict-item]
}
PARSE: dict[Role, Callable[[bytes], object]] = {
    Role.REQUESTS: parse_request,
    Role.RESPONSES: parse_response,
}
roles = st.sampled_from([Role.REQUESTS, Role.RESPONSES])


# --- 1. round trips -----------------------------------------------------------------------------


@PROPERTY
@given(slave_ids, requests)
def test_request_round_trip(slave_id: int, request: object) -> None:
    if slave_id == 0 and not isinstance(request, WriteSingleRegister | WriteMultipleRegisters):
        with pytest.raises(CommandRangeError):  # broadcast carries writes only
            encode_request_frame(slave_id, request)  # type: ignore[arg-type]
        return
    wire = encode_request_frame(slave_id, request)  # type: ignore[arg-type]
    assert len(wire) <= MAX_ADU_BYTES
    assert crc16_modbus(wire) == 0
    assert decode_frame(wire) == RtuFrame(slave_id, wire[1:-2])
    assert RtuDecoder(Role.REQUESTS).feed(wire) == [RtuFrame(slave_id, wire[1:-2])]
    assert parse_request(wire[1:-2]) == request
    assert encode_request(parse_request(wire[1:-2])) == wire[1:-2]  # type: ignore[arg-type]


@PROPERTY
@given(slave_ids, responses)
def test_response_round_trip(slave_id: int, response: object) -> None:
    if slave_id == 0:
        with pytest.raises(CommandRangeError):  # nothing answers a broadcast
            encode_response_frame(slave_id, response)  # type: ignore[arg-type]
        return
    wire = encode_response_frame(slave_id, response)  # type: ignore[arg-type]
    assert len(wire) <= MAX_ADU_BYTES
    assert crc16_modbus(wire) == 0
    assert RtuDecoder(Role.RESPONSES).feed(wire) == [RtuFrame(slave_id, wire[1:-2])]
    assert parse_response(wire[1:-2]) == response
    assert encode_response(parse_response(wire[1:-2])) == wire[1:-2]  # type: ignore[arg-type]


# Field values well past the protocol's ranges, every function code in every slot.
any_int = st.one_of(st.integers(-2, 0x10001), st.sampled_from([0, 1, 0xFFFF, 0x10000, -1]))
any_function = st.one_of(st.sampled_from(list(FunctionCode)), st.integers(-1, 0x100))
any_words = st.lists(any_int, max_size=130).map(tuple)
loose_requests = st.one_of(
    st.builds(ReadRegisters, any_function, any_int, any_int),
    st.builds(WriteSingleRegister, any_int, any_int),
    st.builds(WriteMultipleRegisters, any_int, any_words),
    st.builds(ReadWriteRegisters, any_int, any_int, any_int, any_words),
)
loose_responses = st.one_of(
    st.builds(RegistersResponse, any_function, any_words),
    st.builds(WriteSingleRegister, any_int, any_int),
    st.builds(WriteMultipleResponse, any_int, any_int),
    st.builds(ExceptionResponse, any_function, any_int),
)


@PROPERTY
@given(st.one_of(st.integers(-1, 300), slave_ids), loose_requests)
def test_request_encoding_refuses_or_round_trips(slave_id: int, request: object) -> None:
    try:
        wire = encode_request_frame(slave_id, request)  # type: ignore[arg-type]
    except CommandRangeError:
        return
    assert RtuDecoder(Role.REQUESTS).feed(wire) == [RtuFrame(slave_id, wire[1:-2])]
    assert parse_request(wire[1:-2]) == request


@PROPERTY
@given(st.one_of(st.integers(-1, 300), slave_ids), loose_responses)
@example(9, RegistersResponse(FunctionCode.WRITE_SINGLE_REGISTER, (0x0102,)))  # no frame
@example(9, RegistersResponse(0x83, ()))  # encodes as an exception response, 83 00
@example(9, RegistersResponse(-1, (0x0102,)))  # struct.error, not a graspio error
def test_response_encoding_refuses_or_round_trips(slave_id: int, response: object) -> None:
    """The codec's contract (modbus_pdu docstring): encoding validates every field and raises
    CommandRangeError for values the protocol cannot carry, so what it does encode decodes."""
    try:
        wire = encode_response_frame(slave_id, response)  # type: ignore[arg-type]
    except CommandRangeError:
        return
    assert RtuDecoder(Role.RESPONSES).feed(wire) == [RtuFrame(slave_id, wire[1:-2])]
    assert parse_response(wire[1:-2]) == response


# --- streams: frames, garbage, splits -------------------------------------------------------------


@st.composite
def valid_frames(draw: st.DrawFn, role: Role) -> bytes:
    pdu = draw(PDUS[role])
    broadcast = role is Role.REQUESTS and isinstance(
        pdu, WriteSingleRegister | WriteMultipleRegisters
    )
    return ENCODE[role](draw(st.integers(0 if broadcast else 1, 247)), pdu)


@st.composite
def header_like(draw: st.DrawFn, role: Role) -> bytes:
    """Bytes that look like the start of a long frame of this role: a slave id, a function code
    whose length comes from a byte count, and a large byte count (pymodbus's stall)."""
    slave = draw(st.integers(1, 247))
    count = draw(st.integers(0xC0, 0xFF))
    if role is Role.RESPONSES:
        function = draw(st.sampled_from([0x03, 0x04, 0x17]))
        head = bytes((slave, function, count))
    elif draw(st.booleans()):  # FC16: id, fc, address, quantity, byte count
        head = bytes((slave, 0x10)) + draw(st.binary(min_size=4, max_size=4)) + bytes((count,))
    else:  # FC23: id, fc, read address, read count, write address, write count, byte count
        head = bytes((slave, 0x17)) + draw(st.binary(min_size=8, max_size=8)) + bytes((count,))
    return head + draw(st.binary(max_size=12))


@st.composite
def corrupted(draw: st.DrawFn, role: Role) -> bytes:
    frame = bytearray(draw(valid_frames(role)))
    for bit in draw(st.lists(st.integers(0, 8 * len(frame) - 1), min_size=1, max_size=3)):
        frame[bit // 8] ^= 1 << (bit % 8)
    return bytes(frame)


@st.composite
def garbage(draw: st.DrawFn, role: Role) -> bytes:
    pieces = st.one_of(
        st.binary(min_size=1, max_size=24),
        header_like(role),
        valid_frames(role).flatmap(lambda f: st.integers(1, len(f) - 1).map(lambda k: f[:k])),
        corrupted(role),
        st.sampled_from([b"\x00", b"\xff" * 4, b"\x09", b"\x09\x03", b"\x09\x10", b"\x09\x83"]),
    )
    return b"".join(draw(st.lists(pieces, min_size=1, max_size=5)))


@st.composite
def streams(draw: st.DrawFn, role: Role) -> bytes:
    segments = st.one_of(valid_frames(role), garbage(role))
    return b"".join(draw(st.lists(segments, max_size=6)))


def _split(data: bytes, sizes: list[int]) -> list[bytes]:
    chunks, at = [], 0
    for size in itertools.cycle(sizes or [len(data) or 1]):
        if at >= len(data):
            break
        chunks.append(data[at : at + size])
        at += size
    return chunks


def _events(decoder: RtuDecoder, role: Role, chunks: list[bytes]) -> list[object]:
    """Feed the chunks; every frame with what parsing it gave (a value or a graspio error).
    Anything but a graspio error escapes and fails the test."""
    events: list[object] = []
    for chunk in chunks:
        try:
            frames = decoder.feed(chunk)
        except GraspioError as exc:  # allowed, though this decoder is not expected to raise
            events.append(("feed error", type(exc)))
            continue
        assert decoder.buffered <= MAX_ADU_BYTES
        for frame in frames:
            try:
                events.append((frame, PARSE[role](frame.pdu)))
            except GraspioError as exc:
                events.append((frame, type(exc)))
    return events


def _frames_of(events: list[object]) -> list[RtuFrame]:
    return [e[0] for e in events if isinstance(e, tuple) and isinstance(e[0], RtuFrame)]


# --- 2. and 3. chunking invariance, totality ------------------------------------------------------


@PROPERTY
@given(roles.flatmap(lambda r: st.tuples(st.just(r), streams(r))), st.lists(st.integers(1, 40)))
def test_chunking_invariance(role_and_stream: tuple[Role, bytes], sizes: list[int]) -> None:
    role, stream = role_and_stream
    whole = _events(RtuDecoder(role), role, [stream])
    assert _events(RtuDecoder(role), role, _split(stream, sizes)) == whole
    assert _events(RtuDecoder(role), role, _split(stream, [1])) == whole


@PROPERTY
@given(
    roles,
    st.booleans(),
    st.lists(st.one_of(st.binary(max_size=64), st.sampled_from([b"\x09\x03\xff", b"\x01\x10"]))),
)
def test_any_bytes_only_graspio_errors_and_bounded_buffer(
    role: Role, detect_unsupported: bool, chunks: list[bytes]
) -> None:
    decoder = RtuDecoder(role, detect_unsupported=detect_unsupported)
    events = _events(decoder, role, chunks)  # asserts the buffer bound after every feed
    if not detect_unsupported:  # that mode frames "the whole buffer", so splits matter there
        assert _events(RtuDecoder(role), role, [b"".join(chunks)]) == events


@settings(PROPERTY, max_examples=25)
@given(roles, st.booleans(), st.integers(300, 900), st.integers(1, 64))
def test_buffer_stays_bounded_under_endless_headers(
    role: Role, detect_unsupported: bool, length: int, chunk: int
) -> None:
    """Back-to-back headers that each promise a 255-byte frame, none ever completed."""
    header = b"\x09\x03\xfa" if role is Role.RESPONSES else b"\x09\x10\x03\xe8\x00\x7b\xf6"
    data = (header * (length // len(header) + 1))[:length]
    decoder = RtuDecoder(role, detect_unsupported=detect_unsupported)
    for piece in _split(data, [chunk]):
        decoder.feed(piece)
        assert decoder.buffered <= MAX_ADU_BYTES


# --- 4. resync ------------------------------------------------------------------------------------


@st.composite
def garbage_then_frames(draw: st.DrawFn, count: int) -> tuple[Role, bytes, list[bytes]]:
    role = draw(roles)
    return role, draw(garbage(role)), [draw(valid_frames(role)) for _ in range(count)]


def _straddled(found: list[RtuFrame], stream: bytes, start: int) -> bool:
    """Whether a frame the decoder emitted sits in the stream across ``start``: a CRC-valid
    candidate overlapping the frame there (a chance CRC match, or a frame truncated by one byte
    that the next frame's first byte completes). No content-based decoder can tell those from a
    real frame, so losing the frame at ``start`` to one is the documented tolerance."""
    for frame in found:
        body = bytes((frame.slave_id,)) + frame.pdu
        wire = body + crc16_modbus_bytes(body)
        at = stream.find(wire)
        while at != -1:
            if at < start < at + len(wire):
                return True
            at = stream.find(wire, at + 1)
    return False


@PROPERTY
@given(garbage_then_frames(1), st.lists(st.integers(1, 40)))
@example(  # a truncated FC16 "response" from slave 0, which never answers: never a candidate
    (
        Role.RESPONSES,
        bytes.fromhex("00 10 00 9b 00 4b f0"),
        [bytes.fromhex("01 06 00 00 00 00 89 ca")],
    ),
    [],
)
def test_frame_after_garbage_is_found(
    case: tuple[Role, bytes, list[bytes]], sizes: list[int]
) -> None:
    role, junk, (frame,) = case
    stream = junk + frame
    decoder = RtuDecoder(role)
    found = _frames_of(_events(decoder, role, _split(stream, sizes)))
    if found[-1:] == [RtuFrame(frame[0], frame[1:-2])]:
        assert decoder.buffered == 0
    else:
        assert _straddled(found, stream, len(junk)), f"frame lost; decoder gave {found}"


@PROPERTY
@given(garbage_then_frames(2), st.lists(st.integers(1, 40)))
def test_two_frames_after_garbage_are_both_found(
    case: tuple[Role, bytes, list[bytes]], sizes: list[int]
) -> None:
    role, junk, (first, second) = case
    stream = junk + first + second
    found = _frames_of(_events(RtuDecoder(role), role, _split(stream, sizes)))
    for frame, start in ((first, len(junk)), (second, len(junk) + len(first))):
        lost = RtuFrame(frame[0], frame[1:-2]) not in found
        assert not lost or _straddled(found, stream, start), f"frame lost; decoder gave {found}"
    assert found[-1] == RtuFrame(second[0], second[1:-2]) or _straddled(
        found, stream, len(junk) + len(first)
    )


# --- 5. corrupted frames --------------------------------------------------------------------------


@PROPERTY
@given(roles.flatmap(lambda r: st.tuples(st.just(r), valid_frames(r))), st.data())
def test_bit_flipped_frames_are_rejected(
    role_and_frame: tuple[Role, bytes], data: st.DataObject
) -> None:
    """Up to three flipped bits always change a CRC-16/MODBUS residue, so the frame is refused;
    anything a decoder still finds in the bytes (by chance) parses or raises a graspio error, and
    the next valid frame is found."""
    role, frame = role_and_frame
    flips = data.draw(
        st.lists(st.integers(0, 8 * len(frame) - 1), min_size=1, max_size=3, unique=True)
    )
    mutated = bytearray(frame)
    for bit in flips:
        mutated[bit // 8] ^= 1 << (bit % 8)
    with pytest.raises(ChecksumError):
        decode_frame(bytes(mutated))
    decoder = RtuDecoder(role)
    found = _frames_of(_events(decoder, role, [bytes(mutated)]))
    assert RtuFrame(mutated[0], bytes(mutated[1:-2])) not in found
    nxt = data.draw(valid_frames(role))
    after = _frames_of(_events(decoder, role, [nxt]))
    if after[-1:] != [RtuFrame(nxt[0], nxt[1:-2])]:
        assert _straddled(after, bytes(mutated) + nxt, len(mutated)), f"lost; got {after}"


# --- found by construction: a CRC-valid candidate overlapping real frames ------------------------


def _overlap_case() -> tuple[bytes, bytes, bytes]:
    """Garbage ``09 03 0A dc d6`` whose 15-byte FC03 candidate happens to be CRC-valid and ends
    inside the second of two real FC06 responses that follow it. A CRC-16 collision has odds of
    1/65536 per candidate (reliability.md §4.3: fuzzers find such sub-frames in seconds)."""
    first = bytes.fromhex("09 06 03 E8 09 00 0E A2")
    second = bytes.fromhex("09 06 03 E8 01 00 09 62")
    stream = bytes.fromhex("09 03 0A DC D6") + first + second
    assert crc16_modbus(stream[:15]) == 0  # the construction
    return stream, first, second


def test_overlapping_candidate_does_not_depend_on_the_split() -> None:
    """Chunking invariance (§4.4 item 2). Byte by byte the decoder finds both responses; given
    the same bytes at once it takes the earlier-starting 15-byte candidate instead."""
    stream, _, _ = _overlap_case()
    at_once = _frames_of(_events(RtuDecoder(Role.RESPONSES), Role.RESPONSES, [stream]))
    by_byte = _frames_of(_events(RtuDecoder(Role.RESPONSES), Role.RESPONSES, _split(stream, [1])))
    assert at_once == by_byte


def test_overlapping_candidate_costs_at_most_one_frame() -> None:
    """Resync (§4.4 item 4): garbage + valid => the valid frame, or at worst it is lost once and
    the next one recovered. At once, both responses are lost to the garbage candidate."""
    stream, _, second = _overlap_case()
    at_once = _frames_of(_events(RtuDecoder(Role.RESPONSES), Role.RESPONSES, [stream]))
    assert RtuFrame(second[0], second[1:-2]) in at_once
