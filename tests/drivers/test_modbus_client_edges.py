"""ModbusRtuClient's reply matching against scripted replies on an in-process port.

The device here is a stand-in that answers any request with fixed bytes (after a simulated
delay), so the exact bytes a probe saw on a line reach the client's decoder unchanged.
"""

from __future__ import annotations

import itertools

import pytest
from graspio.drivers.errors import DeviceRejectedError, DeviceTimeoutError
from graspio.drivers.modbus_client import ModbusRtuClient
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.device import OutputQueue
from graspio.emulators.hosts.inprocess import publishing, register_url_scheme
from graspio.protocols.modbus_pdu import ExceptionResponse, FunctionCode
from graspio.protocols.modbus_rtu import encode_response_frame

_names = itertools.count()


class Scripted:
    """Answers every request with ``reply``, 1 ms later; counts the requests."""

    def __init__(self, reply: bytes) -> None:
        self.reply = reply
        self.requests = 0
        self.queue = OutputQueue()

    def advance_to(self, now_s: float) -> None:
        pass

    def receive(self, data: bytes, now_s: float) -> None:
        self.requests += 1
        self.queue.put(now_s + 0.001, self.reply)

    def read_output(self, now_s: float) -> bytes:
        return self.queue.pop_due(now_s)

    def next_event_s(self) -> float | None:
        return self.queue.next_ready_s()


def _read(reply: bytes, function: FunctionCode = FunctionCode.READ_INPUT_REGISTERS) -> object:
    register_url_scheme()
    clock = SimulatedClock(10.0)
    with (
        publishing(f"modbus-edge-{next(_names)}", Scripted(reply), clock=clock) as url,
        ModbusRtuClient(url, clock=clock, retries=0) as client,
    ):
        return client.read_registers(9, 0x07D0, 3, function)


def test_the_probes_fc04_reply_is_read_not_taken_for_exception_code_0() -> None:
    """09 04 06 00 09 84 00 C2 C2 23 53: bytes 4..8 are a CRC-valid "exception code 0" frame."""
    assert _read(bytes.fromhex("09 04 06 00 09 84 00 C2 C2 23 53")) == (0x0009, 0x8400, 0xC2C2)


def test_an_exception_for_another_function_is_not_the_answer() -> None:
    """An FC03 exception reply while FC04 was asked is noise: the client times out on it
    rather than reporting a rejection of a request it never made."""
    with pytest.raises(DeviceTimeoutError):
        _read(encode_response_frame(9, ExceptionResponse(0x03, 0x02)))


def test_an_exception_for_the_request_is_still_a_rejection() -> None:
    with pytest.raises(DeviceRejectedError) as raised:
        _read(encode_response_frame(9, ExceptionResponse(0x04, 0x02)))
    assert raised.value.code == 0x02
    assert "slave 9" in str(raised.value) and "illegal data address" in str(raised.value)
