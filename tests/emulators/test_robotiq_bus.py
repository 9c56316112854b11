"""The Robotiq emulator on its line: slave ids, refusals, exception replies, broadcast, register
ranges, wire timing and garbage (specs/README.md, Robotiq; robotiq-modbus.md §1, §2.6, §3.5).
"""

from __future__ import annotations

import pytest
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.plants import AnalyticGripperPlant
from graspio.protocols.crc import crc16_modbus_bytes
from graspio.protocols.modbus_pdu import (
    ExceptionResponse,
    ReadRegisters,
    ReadWriteRegisters,
    RegistersResponse,
    Request,
    WriteMultipleRegisters,
)
from graspio.protocols.modbus_rtu import encode_frame, encode_request_frame
from graspio.protocols.robotiq import (
    COMMAND_ADDRESS,
    STATUS_ADDRESS,
    RobotiqCommand,
    model_spec,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from robotiq_line import FC03, FC04, Line, go, h, line

# -- the line: ids, refusals, broadcast, timing ------------------------------------------------


def reply_frame(body: str) -> bytes:
    return h(body) + crc16_modbus_bytes(h(body))


def test_silence_for_other_ids_bad_crc_and_out_of_block_requests() -> None:
    bus = line()
    good = h("09 03 07 D0 00 01 85 CF")
    ten = encode_request_frame(10, ReadRegisters(FC03, STATUS_ADDRESS, 1))
    assert bus.send(ten, 0.0) == b""  # id 10: not on this line
    assert bus.send(good[:-1] + b"\x00", 0.0) == b""
    refused: list[Request] = [
        ReadRegisters(FC03, STATUS_ADDRESS + 6, 3),
        ReadRegisters(FC04, 0x0000, 1),
        ReadRegisters(FC03, COMMAND_ADDRESS, 9),
        WriteMultipleRegisters(STATUS_ADDRESS, (0, 0, 0)),
        WriteMultipleRegisters(COMMAND_ADDRESS + 7, (1, 2)),
    ]
    for request in refused:
        assert bus.send(encode_request_frame(9, request), 0.0) == b""
    assert bus.send(good, 0.0) == reply_frame("09 03 02 00 00")


def test_exception_replies_when_enabled() -> None:
    bus = line(exceptions=True)
    cases: list[tuple[Request, int, int]] = [
        (ReadRegisters(FC03, STATUS_ADDRESS + 6, 3), 0x03, 0x02),
        (ReadRegisters(FC04, 0x0000, 1), 0x04, 0x02),
        # a count the protocol allows that runs past the 8-register block: 02, not 03
        (ReadRegisters(FC03, COMMAND_ADDRESS, 9), 0x03, 0x02),
        (WriteMultipleRegisters(STATUS_ADDRESS, (0,)), 0x10, 0x02),
        (ReadWriteRegisters(STATUS_ADDRESS, 3, STATUS_ADDRESS, (1,)), 0x17, 0x02),
    ]
    for request, function, code in cases:
        replies = bus.responses(encode_request_frame(9, request), 0.0)
        assert replies == [ExceptionResponse(function, code)]
    read_coils = encode_frame(9, h("01 00 00 00 08"))
    assert bus.responses(read_coils, 0.0) == [ExceptionResponse(1, 1)]


def test_reads_anywhere_inside_a_block() -> None:
    bus = line()
    bus.write(RobotiqCommand(rACT=1, rPR=0x12, rSP=0x34, rFR=0x56), 0.0)
    for start in range(8):
        for count in range(1, 9 - start):
            request = ReadRegisters(FC04, COMMAND_ADDRESS + start, count)
            (reply,) = bus.responses(encode_request_frame(9, request))
            expected = ((0x0100, 0x0012, 0x3456) + (0,) * 5)[start : start + count]
            assert reply == RegistersResponse(FC04, expected)
            status = ReadRegisters(FC03, STATUS_ADDRESS + start, count)
            (reply,) = bus.responses(encode_request_frame(9, status))
            assert isinstance(reply, RegistersResponse) and len(reply.values) == count
    (full,) = bus.responses(encode_request_frame(9, ReadRegisters(FC03, STATUS_ADDRESS, 8)), 0.1)
    assert isinstance(full, RegistersResponse) and full.values[3:] == (0,) * 5


def test_broadcast_activates_every_gripper_silently() -> None:
    bus = Line(robotiq_bus({9: "2F-85", 10: "Hand-E"}))
    activate = WriteMultipleRegisters(COMMAND_ADDRESS, RobotiqCommand(rACT=1).to_registers())
    assert bus.send(encode_request_frame(0, activate), 0.0) == b""
    assert bus.status(1.1, slave=9).gSTA == 3
    assert bus.status(1.1, slave=10).gSTA == 3


def test_two_grippers_on_one_bus_answer_independently() -> None:
    server = robotiq_bus({9: "2F-85", 10: "2F-140"}, plant={10: AnalyticGripperPlant(70.0)})
    bus = Line(server)
    bus.activate(slave=9)
    assert bus.status(slave=10).gripper_status == 0x00  # untouched
    bus.activate(at_s=2.0, slave=10)
    bus.write(go(255), 3.2, slave=9)
    bus.write(go(255, force=0), 3.2, slave=10)
    nine, ten = bus.status(5.0, slave=9), bus.status(5.0, slave=10)
    assert (nine.gOBJ, nine.gPO) == (3, 230)
    assert ten.gOBJ == 2
    spec = model_spec("2F-140")
    assert spec.count_to_mm(ten.gPO) == pytest.approx(70.0, abs=1.5)


def test_wire_timing_at_115200() -> None:
    bus = line(wire_timing=True)
    request = h("09 03 07 D0 00 03 04 0E")
    assert bus.send(request, 1.0) == b""
    ready_s = bus.server.next_event_s()
    assert ready_s is not None and ready_s - 1.0 == pytest.approx(19 * 10 / 115200)
    assert ready_s - 1.0 == pytest.approx(1.65e-3, abs=1e-5)
    assert bus.server.read_output(1.0 + 1.6e-3) == b""
    assert len(bus.server.read_output(ready_s)) == 11


junk = st.one_of(
    st.binary(max_size=30),
    st.binary(max_size=6).map(lambda b: h("09 10 03 E8 00 7F FE") + b),  # a huge header
    st.binary(max_size=6).map(lambda b: h("09 17 07 D0") + b),
)


@settings(max_examples=150, deadline=None)
@given(st.lists(junk, max_size=3).map(b"".join))
def test_garbage_before_a_request_never_costs_the_request(garbage: bytes) -> None:
    bus = line()
    poll = h("09 03 07 D0 00 01 85 CF")
    reply = bus.send(garbage + poll, 0.0)
    assert reply.endswith(reply_frame("09 03 02 00 00"))


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.tuples(st.binary(max_size=40), st.floats(0.0, 0.02)), max_size=10),
    st.booleans(),
)
def test_any_byte_stream_is_absorbed_without_error(
    chunks: list[tuple[bytes, float]], exceptions: bool
) -> None:
    bus = line(exceptions=exceptions)
    for data, pause_s in chunks:
        bus.send(data, bus.now + pause_s)
    assert bus.status(bus.now + 0.01).gPO == 3
