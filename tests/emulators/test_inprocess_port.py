"""The in-process ``graspio://`` pyserial URL: wall-clock and simulated-time semantics, the
registry and factories, and the independent clients that open ports by URL (pymodbus's sync
client, python-can's slcan).

The devices are tiny scripted `ByteDevice`s defined here. Simulated-time assertions are exact;
wall-clock ones only bound "it answered at all".
"""

from __future__ import annotations

import importlib
import threading
import time
from collections.abc import Iterator

import can
import pytest
import serial
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.device import OutputQueue
from graspio.emulators.hosts import inprocess
from graspio.emulators.hosts.inprocess import (
    HANDLER_PACKAGE,
    EndpointBusyError,
    EndpointNotFoundError,
    EndpointUnpublishedError,
    InvalidPortUrlError,
    SimulatedDeadlockError,
    publishing,
)
from graspio.emulators.hosts.protocol_graspio import RX_CAPACITY
from graspio.protocols.crc import crc16_modbus_bytes
from pymodbus.client import ModbusSerialClient

ANSWER_S = 5.0


class DelayedEcho:
    """Answers ``prefix + data`` released ``delay_s`` after the request arrived."""

    def __init__(self, delay_s: float = 0.0, prefix: bytes = b"OK:") -> None:
        self.delay_s = delay_s
        self.prefix = prefix
        self.queue = OutputQueue()
        self.advanced_to: list[float] = []

    def advance_to(self, now_s: float) -> None:
        self.advanced_to.append(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        self.queue.put(now_s + self.delay_s, self.prefix + data)

    def read_output(self, now_s: float) -> bytes:
        return self.queue.pop_due(now_s)

    def next_event_s(self) -> float | None:
        return self.queue.next_ready_s()


class HoldingRegisters(DelayedEcho):
    """Modbus RTU FC03 for one slave: register i reads i + 1; reply after ``delay_s``."""

    def __init__(self, slave_id: int, delay_s: float) -> None:
        super().__init__(delay_s)
        self.slave_id = slave_id
        self._rx = bytearray()

    def receive(self, data: bytes, now_s: float) -> None:
        self._rx += data
        while len(self._rx) >= 8:
            frame, self._rx = bytes(self._rx[:8]), self._rx[8:]
            assert frame[0] == self.slave_id and frame[1] == 0x03
            assert crc16_modbus_bytes(frame[:6]) == frame[6:]
            start, count = int.from_bytes(frame[2:4]), int.from_bytes(frame[4:6])
            body = b"".join((start + i + 1).to_bytes(2) for i in range(count))
            pdu = bytes([self.slave_id, 0x03, 2 * count]) + body
            self.queue.put(now_s + self.delay_s, pdu + crc16_modbus_bytes(pdu))


class SlcanAdapter(DelayedEcho):
    """Enough SLCAN for python-can: after ``O\\r`` (open) it sends one frame, 0x123 [AB CD]."""

    def __init__(self) -> None:
        super().__init__()
        self.lines: list[bytes] = []
        self._rx = bytearray()

    def receive(self, data: bytes, now_s: float) -> None:
        self._rx += data
        while b"\r" in self._rx:
            line, _, rest = bytes(self._rx).partition(b"\r")
            self._rx = bytearray(rest)
            self.lines.append(line)
            if line == b"O":
                self.queue.put(now_s, b"t1232ABCD\r")


@pytest.fixture(autouse=True)
def url_scheme() -> Iterator[None]:
    inprocess.register_url_scheme()
    yield
    inprocess.unregister_url_scheme()


def test_round_trip_on_the_wall_clock() -> None:
    with publishing("echo", DelayedEcho(0.01)) as url:
        assert url == "graspio://echo"
        with serial.serial_for_url(url, timeout=ANSWER_S) as port:
            sent_at = time.monotonic()
            port.write(b"ping")
            assert port.read(7) == b"OK:ping"
            assert time.monotonic() - sent_at >= 0.01  # released at its time, not before


def test_a_client_that_never_reads_meets_a_bounded_receive_buffer() -> None:
    # 50 writes of 4000 bytes echoed at once (200 kB) while the client only polls in_waiting:
    # the port keeps the first RX_CAPACITY bytes, as a tty's full receive buffer does, and
    # counts the rest; once read out, the next exchange is whole.
    chunks = [bytes([n]) * 4000 for n in range(50)]
    with (
        publishing("flood", DelayedEcho()) as url,
        serial.serial_for_url(url, timeout=ANSWER_S) as port,
    ):
        for chunk in chunks:
            port.write(chunk)
            assert port.in_waiting <= RX_CAPACITY
        sent = b"".join(b"OK:" + c for c in chunks)
        assert port.in_waiting == RX_CAPACITY
        assert port.dropped_bytes == len(sent) - RX_CAPACITY
        assert port.read(RX_CAPACITY) == sent[:RX_CAPACITY]
        port.write(b"ping")
        assert port.read(7) == b"OK:ping"
        assert port.dropped_bytes == len(sent) - RX_CAPACITY


def test_a_read_advances_simulated_time_exactly_to_the_release() -> None:
    clock = SimulatedClock(10.0)
    with (
        publishing("echo", DelayedEcho(0.0123), clock=clock) as url,
        serial.serial_for_url(url, timeout=1.0) as port,
    ):
        port.write(b"ping")
        assert clock.now() == 10.0
        assert port.read(7) == b"OK:ping"
        assert clock.now() == 10.0 + 0.0123


def test_a_timeout_on_simulated_time_ends_at_the_deadline_without_sleeping() -> None:
    clock = SimulatedClock(5.0)
    with (
        publishing("echo", DelayedEcho(), clock=clock) as url,
        serial.serial_for_url(url, timeout=100.0) as port,
    ):
        wall = time.monotonic()
        assert port.read(1) == b""
        assert clock.now() == 5.0 + 100.0
        assert time.monotonic() - wall < ANSWER_S  # 100 simulated seconds, no real sleep
        port.write(b"x")
        assert port.read(10) == b"OK:x"  # short: returns what came, at the deadline
        assert clock.now() == 105.0 + 100.0


def test_a_read_that_could_never_end_on_simulated_time_is_an_error() -> None:
    clock = SimulatedClock()
    with (
        publishing("echo", DelayedEcho(0.5), clock=clock) as url,
        serial.serial_for_url(url, timeout=None) as port,
    ):
        port.write(b"x")
        assert port.read(4) == b"OK:x"  # an event pending: a blocking read ends there
        assert clock.now() == 0.5
        with pytest.raises(SimulatedDeadlockError):
            port.read(1)


def test_a_non_blocking_read_does_not_move_time() -> None:
    clock = SimulatedClock()
    with (
        publishing("echo", DelayedEcho(0.5), clock=clock) as url,
        serial.serial_for_url(url, timeout=0) as port,
    ):
        port.write(b"x")
        assert port.read(4) == b""
        assert clock.now() == 0.0


def test_in_waiting_polls_step_simulated_time_toward_the_next_event() -> None:
    clock = SimulatedClock()
    with (
        publishing("echo", DelayedEcho(0.0035), clock=clock, poll_step_s=0.001) as url,
        serial.serial_for_url(url, timeout=0) as port,
    ):
        port.write(b"x")
        polls = [port.in_waiting for _ in range(5)]
        assert polls == [0, 0, 0, 4, 4]
        assert clock.now() == 0.0035  # never past the event; idle polls do not move time
        assert port.read(4) == b"OK:x"


def test_in_waiting_can_be_made_pure() -> None:
    clock = SimulatedClock()
    with (
        publishing("echo", DelayedEcho(0.0035), clock=clock, poll_step_s=0) as url,
        serial.serial_for_url(url, timeout=0) as port,
    ):
        port.write(b"x")
        assert [port.in_waiting for _ in range(3)] == [0, 0, 0]
        assert clock.now() == 0.0


def test_open_discards_output_meant_for_an_earlier_client() -> None:
    device = DelayedEcho()
    with publishing("echo", device) as url:
        device.queue.put(0.0, b"stale")
        with serial.serial_for_url(url, timeout=0) as port:
            assert port.read(5) == b""


def test_a_factory_builds_a_fresh_device_from_the_query() -> None:
    queries: list[dict[str, list[str]]] = []

    def factory(query: dict[str, list[str]]) -> tuple[DelayedEcho, None]:
        queries.append(query)
        return DelayedEcho(prefix=query["model"][0].encode() + b":"), None

    inprocess.register_factory("robotiq", factory)
    inprocess.register_factory("robotiq", factory)  # the same again: nothing happens
    try:
        url = "graspio://robotiq?model=Hand-E&slave_id=9"
        for _ in range(2):
            with serial.serial_for_url(url, timeout=ANSWER_S) as port:
                port.write(b"x")
                assert port.read(8) == b"Hand-E:x"
        assert queries == [{"model": ["Hand-E"], "slave_id": ["9"]}] * 2
        assert inprocess.published_names() == ()
        with pytest.raises(ValueError, match="different factory"):
            inprocess.register_factory("robotiq", lambda q: (DelayedEcho(), None))
        with pytest.raises(InvalidPortUrlError, match="refused"):
            serial.serial_for_url("graspio://robotiq?slave_id=9")  # no model: KeyError inside
    finally:
        inprocess.unregister_factory("robotiq")
    assert inprocess.factory_kinds() == ()


def test_a_published_endpoint_wins_and_takes_no_query() -> None:
    inprocess.register_factory("robotiq", lambda q: (DelayedEcho(prefix=b"factory:"), None))
    try:
        with publishing("robotiq", DelayedEcho(prefix=b"published:")) as url:
            with serial.serial_for_url(url, timeout=ANSWER_S) as port:
                port.write(b"x")
                assert port.read(11) == b"published:x"
            with pytest.raises(InvalidPortUrlError, match="takes no query"):
                serial.serial_for_url(url + "?model=2F-85")
    finally:
        inprocess.unregister_factory("robotiq")


def test_an_unknown_name_says_what_is_published() -> None:
    with (
        publishing("left-hand", DelayedEcho()),
        pytest.raises(EndpointNotFoundError, match="left-hand") as caught,
    ):
        serial.serial_for_url("graspio://right-hand")
    assert isinstance(caught.value, serial.SerialException)
    for bad in ("graspio://", "graspio://a b", "graspio://x?=&"):
        with pytest.raises(InvalidPortUrlError):
            serial.serial_for_url(bad)


def test_registering_the_scheme_is_explicit_and_idempotent() -> None:
    inprocess.register_url_scheme()
    inprocess.register_url_scheme()
    assert serial.protocol_handler_packages.count(HANDLER_PACKAGE) == 1
    inprocess.unregister_url_scheme()
    inprocess.unregister_url_scheme()
    assert HANDLER_PACKAGE not in serial.protocol_handler_packages
    importlib.import_module("graspio.emulators.hosts.protocol_graspio")  # no side effect
    assert HANDLER_PACKAGE not in serial.protocol_handler_packages
    with pytest.raises(ValueError, match="not known"):
        serial.serial_for_url("graspio://anything")


def test_a_closed_port_raises_port_not_open() -> None:
    with publishing("echo", DelayedEcho()) as url:
        port = serial.serial_for_url(url, timeout=0)
        port.close()
        port.close()
        with pytest.raises(serial.PortNotOpenError):
            port.read(1)
        with pytest.raises(serial.PortNotOpenError):
            port.write(b"x")
        port.open()  # and it opens again
        port.close()


def test_exclusive_opens_exclude_each_other_only() -> None:
    with publishing("echo", DelayedEcho()) as url:
        first = serial.serial_for_url(url, exclusive=True)
        with pytest.raises(EndpointBusyError):
            serial.serial_for_url(url, exclusive=True)
        serial.serial_for_url(url).close()  # advisory, like flock on a pty
        first.close()
        serial.serial_for_url(url, exclusive=True).close()


def test_unpublishing_under_an_open_port_is_a_disconnect() -> None:
    with publishing("echo", DelayedEcho()) as url:
        port = serial.serial_for_url(url, timeout=0)
    with pytest.raises(EndpointUnpublishedError):
        port.read(1)
    assert isinstance(EndpointUnpublishedError("x"), serial.SerialException)
    port.close()


def test_cancel_read_and_a_write_from_another_thread_wake_a_blocked_reader() -> None:
    with (
        publishing("echo", DelayedEcho()) as url,
        serial.serial_for_url(url, timeout=None) as port,
    ):
        got: list[bytes] = []
        reader = threading.Thread(target=lambda: got.append(port.read(4)))
        reader.start()
        time.sleep(0.05)
        port.write(b"x")
        reader.join(ANSWER_S)
        assert got == [b"OK:x"]

        reader = threading.Thread(target=lambda: got.append(port.read(4)))
        reader.start()
        time.sleep(0.05)
        port.cancel_read()
        reader.join(ANSWER_S)
        assert not reader.is_alive() and got[1] == b""


@pytest.mark.parametrize("clock", [None, SimulatedClock(100.0)], ids=["wall", "simulated"])
def test_pymodbus_sync_client_reads_registers(clock: SimulatedClock | None) -> None:
    with publishing("modbus", HoldingRegisters(slave_id=9, delay_s=0.004), clock=clock) as url:
        client = ModbusSerialClient(port=url, baudrate=115200, timeout=1.0, retries=0)
        assert client.connect()
        try:
            for start in (0, 10):
                result = client.read_holding_registers(start, count=3, device_id=9)
                assert not result.isError(), result
                assert result.registers == [start + 1, start + 2, start + 3]
        finally:
            client.close()  # type: ignore[no-untyped-call]
    if clock is not None:
        assert clock.now() >= 100.0 + 2 * 0.004


def test_python_can_slcan_receives_a_frame() -> None:
    adapter = SlcanAdapter()
    with publishing("slcan", adapter) as url:
        bus = can.Bus(interface="slcan", channel=url, sleep_after_open=0, rtscts=False)
        try:
            message = bus.recv(timeout=ANSWER_S)
            assert message is not None
            assert message.arbitration_id == 0x123 and bytes(message.data) == b"\xab\xcd"
            bus.send(can.Message(arbitration_id=0x321, data=[1], is_extended_id=False))
        finally:
            bus.shutdown()
    assert b"O" in adapter.lines and b"t321101" in adapter.lines
