"""An RTU decoder interrupted inside `feed` (SIGTERM or Ctrl-C landing in
`ModbusRtuClient.transact`) still resets and decodes the next frame.

The interrupt is simulated by making the decoder's CRC raise ``KeyboardInterrupt`` on its n-th
call, with the traceback kept alive afterwards, as an interrupted client's frame keeps it while
the error unwinds. A memoryview of the decoder's bytearray held by that frame made ``reset()``
raise ``BufferError: Existing exports of data``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from unittest import mock

import pytest
from graspio.protocols import modbus_rtu
from graspio.protocols.crc import crc16_modbus
from graspio.protocols.modbus_pdu import FunctionCode, RegistersResponse
from graspio.protocols.modbus_rtu import Role, RtuDecoder, RtuFrame, encode_response_frame
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

FC04 = FunctionCode.READ_INPUT_REGISTERS
REPLY = encode_response_frame(9, RegistersResponse(FC04, (0x0009, 0x8400, 0xC2C2)))
OTHER = encode_response_frame(9, RegistersResponse(FC04, (1, 2, 3, 4)))


@contextmanager
def crc_interrupted_at(call: int) -> Iterator[None]:
    """The decoder's CRC raises KeyboardInterrupt on its ``call``-th use, holding its argument
    (whatever the decoder handed it) in the frame the traceback keeps."""
    calls = 0

    def interrupted(data: bytes | bytearray | memoryview, crc: int = 0xFFFF) -> int:
        nonlocal calls
        calls += 1
        result = crc16_modbus(data, crc)
        if calls == call:
            raise KeyboardInterrupt
        return result

    with mock.patch.object(modbus_rtu, "crc16_modbus", interrupted):
        yield


def test_reset_works_while_the_interrupted_frame_is_still_alive() -> None:
    decoder = RtuDecoder(Role.RESPONSES, slave_ids=(9,), functions=(FC04,))
    with crc_interrupted_at(1), pytest.raises(KeyboardInterrupt) as interrupt:
        decoder.feed(REPLY)
    assert interrupt.traceback  # the frames (and their locals) are still referenced here
    assert decoder.reset() == len(REPLY)
    assert decoder.buffered == 0
    assert decoder.feed(OTHER) == [RtuFrame(9, OTHER[1:-2])]
    # feed() grows and shrinks the same bytearray: that works too with the traceback alive.
    assert decoder.feed(b"\x00\x13" + REPLY) == [RtuFrame(9, REPLY[1:-2])]
    del interrupt


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    garbage=st.binary(max_size=40),
    chunks=st.lists(st.integers(1, 30), min_size=1, max_size=8),
    call=st.integers(1, 40),
    reset_before=st.booleans(),
)
def test_an_interrupt_at_any_crc_then_reset_leaves_a_working_decoder(
    garbage: bytes, chunks: list[int], call: int, reset_before: bool
) -> None:
    """Feed garbage and a reply split into chunks, interrupted at the ``call``-th CRC (or not
    at all, if the stream needs fewer); reset (as transact does before its next request) and
    the next reply, whole or byte by byte, comes out exactly once."""
    decoder = RtuDecoder(Role.RESPONSES, slave_ids=(9,), functions=(FC04,))
    stream = garbage + REPLY
    kept: list[BaseException] = []  # the tracebacks stay alive, as in an unwinding client
    with crc_interrupted_at(call):
        position = 0
        for size in chunks * 10:
            if position >= len(stream):
                break
            try:
                decoder.feed(stream[position : position + size])
            except KeyboardInterrupt as error:
                kept.append(error)
                if reset_before:
                    decoder.reset()
            position += size
    decoder.reset()
    assert decoder.buffered == 0
    assert decoder.feed(OTHER) == [RtuFrame(9, OTHER[1:-2])]
    by_byte = [frame for byte in OTHER for frame in decoder.feed(bytes((byte,)))]
    assert by_byte == [RtuFrame(9, OTHER[1:-2])]
    assert len(kept) <= 1
