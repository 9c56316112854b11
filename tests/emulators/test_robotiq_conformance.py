"""Conformance points independent clients found (issue 13), each pinned by a golden frame:

- gPR echoes rPR as soon as a command is taken, with or without a go (robotiq-modbus.md §2.5,
  §3.2: the manual's FC23 reply carries gPR 0xE6 with gGTO 0);
- with exceptions on, a count of 0 or above the protocol's maximum answers 03 (illegal data
  value) and a range that runs past the register block answers 02 (illegal data address), as
  the Modbus application protocol (V1.1b3 §6.3, §6.12, §6.17) orders the checks.
"""

from __future__ import annotations

import struct

import pytest
from graspio.protocols.crc import crc16_modbus_bytes
from graspio.protocols.robotiq import RobotiqCommand
from robotiq_line import go, h, line

SLAVE = 9


def _frame(pdu: bytes) -> bytes:
    """An RTU frame from a hand-built PDU (the codec refuses to encode the bad counts)."""
    raw = bytes((SLAVE,)) + pdu
    return raw + crc16_modbus_bytes(raw)


def _exception(function: int, code: int) -> bytes:
    return _frame(bytes((function | 0x80, code)))


def _read(function: int, address: int, count: int) -> bytes:
    return _frame(struct.pack(">BHH", function, address, count))


def _write(address: int, count: int, words: int | None = None) -> bytes:
    """FC16 with quantity ``count`` and ``words`` registers of data (default: ``count``)."""
    words = count if words is None else words
    return _frame(struct.pack(">BHHB", 0x10, address, count, 2 * words) + bytes(2 * words))


def _read_write(
    read_address: int, read_count: int, write_address: int, count: int, words: int | None = None
) -> bytes:
    words = count if words is None else words
    head = struct.pack(">BHHHHB", 0x17, read_address, read_count, write_address, count, 2 * words)
    return _frame(head + bytes(2 * words))


# -- gPR echoes rPR --------------------------------------------------------------------------------


def test_the_manuals_fc23_example_echoes_the_written_position_without_a_go() -> None:
    bus = line()
    bus.activate()  # rACT 1, rGTO 0: activated and idle (0x31), no go pending
    before = bus.status(1.2)
    assert before.gGTO == 0 and before.gPR == 0
    # Silence for over a second, as in the manual's example (its reply shows gFLT 0x09).
    reply = bus.send(h("09 17 07 D0 00 02 03 E9 00 02 04 00 E6 3C C8 2D 0C"), 2.5)
    # The manual's unit answered status 0x01 (gACT 1, gSTA 0); an activated one says 0x31.
    # Fault 0x09 and the echo 0xE6 are the manual's bytes.
    body = h("09 17 04 31 00 09 E6")
    assert reply == body + crc16_modbus_bytes(body)
    after = bus.status(2.6)
    assert (after.gGTO, after.gPR) == (0, 0xE6)
    assert after.gPO == before.gPO  # well received, and nothing moves without rGTO


def test_an_fc16_write_without_a_go_is_echoed_by_the_next_update() -> None:
    bus = line()
    bus.activate()
    bus.write(RobotiqCommand(rACT=1, rPR=0x80), 1.2)
    status = bus.status(1.25)
    assert (status.gGTO, status.gPR) == (0, 0x80)
    bus.write(go(0x40), 1.3)
    status = bus.status(1.35)
    assert (status.gGTO, status.gPR) == (1, 0x40)


# -- exception codes -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("request_frame", "function", "code"),
    [
        # past the 8-register blocks at 0x07D0 (status) and 0x03E8 (command): 02
        (_read(0x03, 0x07D0, 9), 0x03, 0x02),
        (_read(0x04, 0x07D5, 4), 0x04, 0x02),
        (_read(0x03, 0x03E8, 125), 0x03, 0x02),
        (_write(0x03E8, 9), 0x10, 0x02),
        (_write(0x03EF, 2), 0x10, 0x02),
        (_read_write(0x07D0, 9, 0x03E8, 3), 0x17, 0x02),
        (_read_write(0x07D0, 3, 0x03E8, 121), 0x17, 0x02),
        # a count of 0 or above the protocol's maximum: 03
        (_read(0x03, 0x07D0, 0), 0x03, 0x03),
        (_read(0x04, 0x07D0, 126), 0x04, 0x03),
        (_read_write(0x07D0, 0, 0x03E8, 3), 0x17, 0x03),
        (_read_write(0x07D0, 126, 0x03E8, 3), 0x17, 0x03),
        # 122 registers of data would not fit an RTU frame (256 bytes): the quantity says it
        (_read_write(0x07D0, 3, 0x03E8, 122, words=1), 0x17, 0x03),
    ],
)
def test_ranges_past_the_block_answer_02_and_bad_counts_03(
    request_frame: bytes, function: int, code: int
) -> None:
    bus = line(exceptions=True)
    bus.activate()
    assert bus.send(request_frame, 1.2) == _exception(function, code)
    assert bus.status(1.3).gSTA == 3  # a refused request changes nothing


def test_fc16_counts_of_0_and_above_123_answer_03() -> None:
    """124 registers of data would not fit an RTU frame (256 bytes), so the quantity field
    alone says 124; a count of 0 comes with no data at all."""
    bus = line(exceptions=True)
    bus.activate()
    assert bus.send(_write(0x03E8, 0), 1.2) == _exception(0x10, 0x03)
    assert bus.send(_write(0x03E8, 124, words=1), 1.3) == _exception(0x10, 0x03)
    assert bus.send(_write(0x03E8, 123, words=1), 1.4) == _exception(0x10, 0x03)  # byte count


def test_without_exceptions_the_same_requests_get_silence() -> None:
    bus = line()
    bus.activate()
    assert bus.send(_read(0x03, 0x07D0, 9), 1.2) == b""
    assert bus.send(_read(0x03, 0x07D0, 0), 1.3) == b""
