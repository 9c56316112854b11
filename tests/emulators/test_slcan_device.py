"""`SlcanDevice`, the emulated Lawicel adapter: first as a `ByteDevice` driven with explicit
times (exact), then on a real pty through python-can's own slcan interface, the independent
client (ARCHITECTURE.md "Testing shape").

The bus behind it is the small `ScriptedBus` of tests/support (0x00B -> 0x566.. after 150 us;
optional 0x540 broadcast). Wall-clock assertions only bound "it answered at all".
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator

import can
import pytest
import serial
from can.interfaces.slcan import slcanBus
from graspio.emulators.hosts.pty_host import PtyHost
from graspio.emulators.hosts.slcan_device import OUTPUT_CAPACITY, SlcanDevice
from graspio.protocols.can_frame import CanFrame
from graspio.protocols.slcan import MAX_LINE, StatusFlag, parse_frame
from scripted_can import BROADCAST_ID, REPLY_IDS, REQUEST_ID, ScriptedBus, reply_due_s

ANSWER_S = 5.0
OPEN = b"S8\rO\r"


def _opened(bus: ScriptedBus | None = None, *, max_line: int = MAX_LINE) -> SlcanDevice:
    device = SlcanDevice(bus or ScriptedBus(), max_line=max_line)
    device.receive(OPEN, 0.0)
    assert device.read_output(0.0) == b"\r\r"
    return device


# -- the adapter's state machine, exact times ------------------------------------------------


def test_powers_up_closed_and_needs_a_bit_rate_before_open() -> None:
    device = SlcanDevice(ScriptedBus())
    device.receive(b"t00B1AA\rO\rC\rS8\rO\rO\rC\rC\r", 0.0)
    # t while closed, O without S, C while closed: BEL; S8, O: CR; O again: BEL; C, C: CR, BEL.
    assert device.read_output(0.0) == b"\a\a\a\r\r\a\r\a"
    assert not device.is_open and device.bitrate == 1_000_000


def test_python_can_opening_sequence_is_answered() -> None:
    device = SlcanDevice(ScriptedBus())
    device.receive(b"C\rS8\r\rO\rO\r", 0.0)
    out = device.read_output(0.0)
    assert out == b"\a\r\r\r\a"  # the empty line is OK here; python-can accepts CR or BEL
    assert device.is_open


def test_transmit_goes_to_the_bus_and_the_reply_comes_out_when_due() -> None:
    bus = ScriptedBus(replies=2)
    device = _opened(bus)
    device.receive(b"t00B2A1B2\r", 1.0)
    assert device.read_output(1.0) == b"z\r"
    assert bus.received == [(1.0, CanFrame(REQUEST_ID, b"\xa1\xb2"))]
    due = reply_due_s(1.0, 2, 0)
    assert device.next_event_s() == due
    assert device.read_output(due - 1e-9) == b""
    assert device.read_output(due) == b"t5662A1B2\r"
    assert device.read_output(reply_due_s(1.0, 2, 1)) == b"t5862A1B2\r"
    assert device.next_event_s() is None
    assert (device.frames_to_bus, device.frames_from_bus) == (1, 2)


def test_extended_and_remote_transmits_are_acknowledged_z() -> None:
    bus = ScriptedBus()
    device = _opened(bus)
    device.receive(b"T123456782AABB\rr0003\rR000000018\r", 0.0)
    assert device.read_output(0.0) == b"Z\rz\rZ\r"
    assert [f for _, f in bus.received] == [
        CanFrame(0x12345678, b"\xaa\xbb", is_extended_id=True),
        CanFrame(0x000, is_remote_frame=True, remote_dlc=3),
        CanFrame(0x1, is_extended_id=True, is_remote_frame=True, remote_dlc=8),
    ]


def test_timestamps_count_ms_since_open_and_wrap_at_60000() -> None:
    bus = ScriptedBus()
    device = SlcanDevice(bus)
    device.receive(b"S8\rZ1\rO\r", 10.0)
    assert device.read_output(10.0) == b"\r\r\r"
    device.receive(b"t00B0\r", 10.5)
    due = reply_due_s(10.5, 0, 0)
    frame, stamp = parse_frame(device.read_output(due)[2:-1], timestamped=True)
    assert frame == CanFrame(REPLY_IDS[0]) and stamp == int((due - 10.0) * 1000) == 500
    device.receive(b"t00B0\r", 75.0)
    frame, stamp = parse_frame(device.read_output(reply_due_s(75.0, 0, 0))[2:-1], timestamped=True)
    assert stamp == 65_000 - 60_000


def test_setup_commands_only_while_closed() -> None:
    device = _opened()
    device.receive(b"S6\rs0014\rZ1\rM00000000\rmFFFFFFFF\rX0\r", 0.0)
    assert device.read_output(0.0) == b"\a" * 6
    device.receive(b"C\rs0014\rZ1\rM12345678\rm00000000\rX1\r", 0.0)
    assert device.read_output(0.0) == b"\r" * 6
    assert device.bitrate == 1_000_000 and device.timestamps
    assert (device.acceptance_code, device.acceptance_mask) == (0x12345678, 0)


def test_version_serial_and_unknown_commands() -> None:
    device = SlcanDevice(ScriptedBus(), version="0205", serial="AB12")
    device.receive(b"V\rv\rN\rQ\rt12\rd1230\rF\r", 0.0)
    # F (status) is only active while open.
    assert device.read_output(0.0) == b"V0205\rv0205\rNAB12\r\a\a\a\a"


def test_status_flags_report_and_clear_a_fifo_overrun() -> None:
    bus = ScriptedBus(broadcast_period_s=0.01)
    device = SlcanDevice(bus, fifo_frames=3)
    device.receive(b"S8\rX0\rO\r", 0.0)
    device.advance_to(0.05)  # five broadcasts; the FIFO holds three
    assert device.read_output(0.05) == b"\r\r\r"
    assert device.dropped_frames == 2
    device.receive(b"F\rF\rP\rA\rP\r", 0.05)
    assert device.read_output(0.05) == b"F08\rF00\rt54020001\rt54020002\rt54020003\rA\r\r"


def test_a_host_that_never_collects_meets_a_bounded_transmit_buffer() -> None:
    # Auto-poll pushes every bus frame at once; nobody collects for 5 s of a 10 kHz broadcast
    # (50,000 frames, 500 kB of lines): the adapter keeps one buffer of them, drops the rest.
    device = _opened(ScriptedBus(broadcast_period_s=1e-4))
    for ms in range(1, 5001):
        device.advance_to(ms * 1e-3)
        assert device.held_output_bytes <= OUTPUT_CAPACITY
    line = len(b"t54020001\r")
    kept = OUTPUT_CAPACITY // line
    assert device.held_output_bytes == kept * line
    assert device.frames_from_bus >= 49_990
    assert device.dropped_frames == device.frames_from_bus - kept
    assert device.dropped_output_bytes == device.dropped_frames * line
    # What was kept is the oldest, whole and in order, as a FIFO that overflowed keeps it.
    held = device.read_output(5.0)
    assert held.split(b"\r")[:-1] == [b"t5402%04X" % n for n in range(1, kept + 1)]
    # Collected again, the adapter answers: F reports the overrun (and clears it), a transmit
    # reaches the bus and its reply comes back.
    device.receive(b"F\rF\rt00B1AA\r", 5.0)
    answers = [s for s in device.read_output(5.0).split(b"\r") if not s.startswith(b"t540")]
    assert answers[:3] == [b"F%02X" % StatusFlag.DATA_OVERRUN, b"F00", b"z"]
    device.advance_to(5.01)
    assert b"t5661AA\r" in device.read_output(5.01)
    assert device.held_output_bytes == 0


def test_poll_is_an_error_while_auto_poll_is_on() -> None:
    device = _opened()
    device.receive(b"P\rA\r", 0.0)
    assert device.read_output(0.0) == b"\a\a"


def test_frames_are_discarded_while_closed() -> None:
    bus = ScriptedBus(broadcast_period_s=0.01)
    device = SlcanDevice(bus)
    device.advance_to(0.035)
    assert device.read_output(0.035) == b""
    device.receive(OPEN, 0.035)
    assert device.read_output(0.035) == b"\r\r"  # the three broadcasts before open are gone
    assert device.read_output(0.04) == b"t54020004\r"


def test_listen_only_receives_but_refuses_to_transmit() -> None:
    bus = ScriptedBus(broadcast_period_s=0.01)
    device = SlcanDevice(bus)
    device.receive(b"S8\rL\rt00B0\r", 0.0)
    assert device.read_output(0.01) == b"\r\r\at54020001\r"
    assert bus.received == []


def test_a_bit_rate_other_than_the_bus_sees_only_bus_errors() -> None:
    bus = ScriptedBus(broadcast_period_s=0.01)
    device = SlcanDevice(bus)
    device.receive(b"S6\rO\rt00B0\r", 0.0)  # 500 kbit/s on a 1 Mbit/s bus
    assert device.read_output(0.02) == b"\r\rz\r"
    assert bus.received == [] and device.dropped_frames == 2
    device.receive(b"F\r", 0.02)
    assert device.read_output(0.02) == f"F{int(StatusFlag.BUS_ERROR):02X}\r".encode()
    assert not device.on_bus
    assert SlcanDevice(ScriptedBus(), bus_bitrate=None).bus_bitrate is None


def test_an_overlong_line_is_answered_bel_and_counted() -> None:
    device = _opened(max_line=32)
    device.receive(b"t" * 200 + b"\rt00B0\r", 0.0)
    assert device.read_output(0.0) == b"\az\r"
    assert device.dropped_lines == 1


# -- python-can's slcan on a real pty ------------------------------------------------------------


@pytest.fixture
def host() -> Iterator[PtyHost]:
    bus = ScriptedBus(replies=4, broadcast_period_s=None, start_s=time.monotonic())
    with PtyHost(SlcanDevice(bus)).start() as pty_host:
        yield pty_host


def _slcan(path: str, bitrate: int = 1_000_000) -> slcanBus:
    bus = can.Bus(interface="slcan", channel=path, sleep_after_open=0, bitrate=bitrate)
    assert isinstance(bus, slcanBus)
    return bus


def _device(host: PtyHost) -> SlcanDevice:
    assert isinstance(host.device, SlcanDevice)
    return host.device


def _scripted(host: PtyHost) -> ScriptedBus:
    scripted = _device(host).can
    assert isinstance(scripted, ScriptedBus)
    return scripted


def _soon(condition: Callable[[], bool]) -> bool:
    """The host thread handles a command a moment after the client wrote it."""
    deadline = time.monotonic() + ANSWER_S
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.005)
    return condition()


def _closed_soon(host: PtyHost) -> bool:
    return _soon(lambda: not _device(host).is_open)


def _recv_id(bus: can.BusABC, can_id: int) -> can.Message:
    deadline = time.monotonic() + ANSWER_S
    while time.monotonic() < deadline:
        msg = bus.recv(timeout=0.1)
        if msg is not None and msg.arbitration_id == can_id:
            return msg
    raise AssertionError(f"no frame 0x{can_id:X} within {ANSWER_S} s")


def test_python_can_opens_sends_and_receives(host: PtyHost) -> None:
    with _slcan(host.path) as bus:
        before = time.time()
        bus.send(can.Message(arbitration_id=REQUEST_ID, data=[1, 2, 3], is_extended_id=False))
        replies = [_recv_id(bus, can_id) for can_id in REPLY_IDS]
        # Replies came, so the host thread has handled python-can's S8 and O.
        assert _device(host).is_open and _device(host).bitrate == 1_000_000
        assert all(bytes(m.data) == b"\x01\x02\x03" and not m.is_extended_id for m in replies)
        # python-can's slcan stamps frames itself with time.time(), in arrival order.
        stamps = [m.timestamp for m in replies]
        assert stamps == sorted(stamps) and stamps[0] >= before
        assert _scripted(host).received[-1][1] == CanFrame(REQUEST_ID, b"\x01\x02\x03")
        assert bus.get_version(ANSWER_S) == (10, 13)
        assert bus.get_serial_number(ANSWER_S) == "GRSP"
    assert _closed_soon(host)  # shutdown wrote C


def test_python_can_extended_and_remote_frames_reach_the_bus(host: PtyHost) -> None:
    with _slcan(host.path) as bus:
        bus.send(can.Message(arbitration_id=0x1ABCDEF0, data=[9], is_extended_id=True))
        bus.send(
            can.Message(arbitration_id=0x7FF, is_remote_frame=True, dlc=2, is_extended_id=False)
        )
        bus.send(can.Message(arbitration_id=REQUEST_ID, data=[7], is_extended_id=False))
        _recv_id(bus, REPLY_IDS[0])  # the bus has seen all three by now
    assert [f for _, f in _scripted(host).received][-3:] == [
        CanFrame(0x1ABCDEF0, b"\x09", is_extended_id=True),
        CanFrame(0x7FF, is_remote_frame=True, remote_dlc=2),
        CanFrame(REQUEST_ID, b"\x07"),
    ]


def test_closing_and_reopening_the_port(host: PtyHost) -> None:
    for round_ in range(3):
        with _slcan(host.path) as bus:
            bus.send(can.Message(arbitration_id=REQUEST_ID, data=[round_], is_extended_id=False))
            assert bytes(_recv_id(bus, REPLY_IDS[0]).data) == bytes([round_])
        assert _closed_soon(host)


def test_a_wrong_bit_rate_gets_no_traffic(host: PtyHost) -> None:
    with _slcan(host.path, bitrate=500_000) as bus:
        bus.send(can.Message(arbitration_id=REQUEST_ID, data=[1], is_extended_id=False))
        assert bus.recv(timeout=0.2) is None
        assert _soon(lambda: StatusFlag.BUS_ERROR in _device(host).flags)
    assert _scripted(host).received == []


def test_timestamps_on_the_wire_with_a_raw_client(host: PtyHost) -> None:
    with serial.Serial(host.path, timeout=ANSWER_S) as port:
        port.write(b"S8\rZ1\rO\rt00B0\r")
        assert port.read_until(b"z\r").endswith(b"\r\r\rz\r")
        line = port.read_until(b"\r")
        frame, stamp = parse_frame(line[:-1], timestamped=True)
        assert frame == CanFrame(REPLY_IDS[0]) and stamp is not None
        assert 0 <= stamp <= ANSWER_S * 1000
        port.write(b"C\r")


def test_python_can_reads_frames_with_timestamps_on(host: PtyHost) -> None:
    """python-can never sends Z1, and parses only id, DLC and data: timestamps are ignored."""
    with _slcan(host.path) as bus:
        bus.close()  # slcanBus.close writes C (shutdown closes the port)
        bus._write("Z1")
        bus.open()
        bus.send(can.Message(arbitration_id=REQUEST_ID, data=[0xEE], is_extended_id=False))
        assert bytes(_recv_id(bus, REPLY_IDS[0]).data) == b"\xee"
        assert _device(host).timestamps


def test_periodic_broadcasts_arrive_in_order() -> None:
    scripted = ScriptedBus(replies=0, broadcast_period_s=0.01, start_s=time.monotonic())
    with PtyHost(SlcanDevice(scripted)).start() as pty_host, _slcan(pty_host.path) as bus:
        counters = [int.from_bytes(_recv_id(bus, BROADCAST_ID).data, "big") for _ in range(5)]
    assert counters == sorted(counters) and len(set(counters)) == 5


def test_the_daemon_going_away_raises_instead_of_hanging(host: PtyHost) -> None:
    bus = _slcan(host.path)
    try:
        bus.send(can.Message(arbitration_id=REQUEST_ID, data=[1], is_extended_id=False))
        _recv_id(bus, REPLY_IDS[0])
        host.close()
        started = time.monotonic()
        with pytest.raises(can.CanOperationError):
            for _ in range(100):
                bus.recv(timeout=0.05)
        assert time.monotonic() - started < ANSWER_S
        with pytest.raises(can.CanOperationError):
            bus.send(can.Message(arbitration_id=REQUEST_ID, data=[1], is_extended_id=False))
    finally:
        # python-can quirk: slcanBus.shutdown() writes C first; on a dead port that raises
        # CanOperationError before the serial port is closed, so close it ourselves.
        with contextlib.suppress(can.CanOperationError):
            bus.shutdown()
        bus.serialPortOrig.close()


def test_round_trip_rate_through_python_can_on_a_pty(host: PtyHost) -> None:
    """Prints (does not assert) request/reply throughput: 1 request + 4 replies per round."""
    rounds = 200
    with _slcan(host.path) as bus:
        started = time.perf_counter()
        for i in range(rounds):
            bus.send(can.Message(arbitration_id=REQUEST_ID, data=[i & 0xFF], is_extended_id=False))
            for _ in REPLY_IDS:
                assert bus.recv(timeout=ANSWER_S) is not None
        elapsed = time.perf_counter() - started
    print(
        f"\nslcan on a pty via python-can: {rounds / elapsed:.0f} round trips/s"
        f" ({5 * rounds / elapsed:.0f} frames/s, 1 request + 4 replies)"
    )
