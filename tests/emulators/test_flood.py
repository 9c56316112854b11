"""A client that floods a serial emulator meets a bounded FIFO, as on a UART, not a queue.

Each emulator gets 1 MB of garbage (in the pty host's 4095-byte reads, all at one instant: the
worst a host can do), then one valid request. What it holds is measured by its own byte counts
(`buffer_stats`), never by RSS; the reply must come within `REPLY_BOUND_S` of emulator time.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass

import pytest
from graspio.emulators.device import BufferStats, InputFifo, OutputQueue
from graspio.emulators.firmware.i2c_bridges import bridge_with_sensors
from graspio.emulators.firmware.proximity_board import proximity_board
from graspio.emulators.firmware.remodel_proximity import remodel_proximity
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.firmware.tactile_pads import tactile_pads
from graspio.protocols.crc import crc16_modbus_bytes
from graspio.protocols.framed_messages import MessageType
from graspio.protocols.framed_stream import FrameDecoder, encode_frame

FLOOD_BYTES = 1 << 20
HOST_READ = 4095  # the pty host reads at most this much at a time
REPLY_BOUND_S = 1.0
QUIET_S = 0.02  # a pause longer than every board's idle timer, so a garbage partial frame ends


def _fc03() -> bytes:
    raw = bytes((9, 3, 0x07, 0xD0, 0, 3))
    return raw + crc16_modbus_bytes(raw)


def _modbus_reply(out: bytes) -> bool:
    reply = out[-11:]
    return reply[:3] == b"\x09\x03\x06" and crc16_modbus_bytes(reply[:-2]) == reply[-2:]


def _pong(out: bytes) -> bool:
    frames = FrameDecoder().feed(out)
    return any(f.type == MessageType.PONG and f.payload == b"hi" for f in frames)


@dataclass(frozen=True)
class Case:
    build: Callable[[float], object]
    request: bytes
    answered: Callable[[bytes], bool]


CASES = {
    "robotiq": Case(lambda t: robotiq_bus({9: "2F-85"}, start_s=t), _fc03(), _modbus_reply),
    "robotiq-wire": Case(
        lambda t: robotiq_bus({9: "2F-85"}, wire_timing=True, start_s=t), _fc03(), _modbus_reply
    ),
    "proximity": Case(
        lambda t: proximity_board(start_s=t), encode_frame(MessageType.PING, 0, b"hi"), _pong
    ),
    "tactile-pads": Case(
        lambda t: tactile_pads(start_s=t), encode_frame(MessageType.PING, 0, b"hi"), _pong
    ),
    "remodel-tactile": Case(
        lambda t: remodel_tactile(start_s=t), b"b", lambda out: out.endswith(b"F001")
    ),
    "remodel-proximity": Case(
        lambda t: remodel_proximity(start_s=t), b"b", lambda out: out.endswith(b"P001")
    ),
    "buspirate": Case(
        lambda t: bridge_with_sensors("buspirate", start_s=t),
        bytes(20),
        lambda out: out.endswith(b"BBIO1"),
    ),
    "usb-iss": Case(
        lambda t: bridge_with_sensors("usb-iss", start_s=t),
        bytes((0x5A, 0x01)),
        lambda out: out.endswith(bytes((0x07, 0x07, 0x00))),
    ),
}


def _serve(
    device: object, start_s: float, end_s: float, answered: Callable[[bytes], bool]
) -> float | None:
    """Run ``device`` as a host does, from ``start_s``; when ``answered`` first holds (or None)."""
    out = bytearray()
    t = start_s
    while t <= end_s:
        device.advance_to(t)  # type: ignore[attr-defined]
        out += device.read_output(t)  # type: ignore[attr-defined]
        if answered(bytes(out)):
            return t
        event = device.next_event_s()  # type: ignore[attr-defined]
        t = event if event is not None and event > t else t + 1e-3
    return None


def _stats_bounded(stats: BufferStats) -> None:
    assert 0 <= stats.input_bytes <= stats.input_capacity
    assert 0 <= stats.output_bytes <= stats.output_capacity


@pytest.mark.parametrize("flood", ["garbage", "requests"])
@pytest.mark.parametrize("kind", sorted(CASES))
def test_a_flood_is_dropped_and_counted_and_the_next_request_is_answered(
    kind: str, flood: str
) -> None:
    case = CASES[kind]
    t0 = 10.0
    device = case.build(t0)
    boot_done = _serve(device, t0, t0 + 0.5, lambda out: False) is None  # let it boot
    assert boot_done
    flood_s = t0 + 0.5
    if flood == "garbage":
        garbage = random.Random(kind).randbytes(FLOOD_BYTES)
    else:  # valid requests back to back: the replies must not pile up either
        garbage = (case.request * (FLOOD_BYTES // len(case.request) + 1))[:FLOOD_BYTES]
    device.advance_to(flood_s)  # type: ignore[attr-defined]
    for i in range(0, FLOOD_BYTES, HOST_READ):
        device.receive(garbage[i : i + HOST_READ], flood_s)  # type: ignore[attr-defined]
        _stats_bounded(device.buffer_stats(flood_s))  # type: ignore[attr-defined]
    stats = device.buffer_stats(flood_s)  # type: ignore[attr-defined]
    # Each write is cut at the bound; a line-paced device keeps about one FIFO of the megabyte.
    assert stats.input_dropped >= FLOOD_BYTES - (FLOOD_BYTES // HOST_READ + 1) * 1024
    assert stats.input_capacity <= 8192  # a FIFO, not a megabyte queue

    # The host keeps collecting what the device sends; the client sends its request after a pause.
    _serve(device, flood_s, flood_s + QUIET_S, lambda out: False)
    _stats_bounded(device.buffer_stats(flood_s + QUIET_S))  # type: ignore[attr-defined]
    request_s = flood_s + QUIET_S
    device.advance_to(request_s)  # type: ignore[attr-defined]
    device.receive(case.request, request_s)  # type: ignore[attr-defined]
    answered_s = _serve(device, request_s, request_s + REPLY_BOUND_S, case.answered)
    assert answered_s is not None, f"{kind}: no reply within {REPLY_BOUND_S} s after the flood"
    _stats_bounded(device.buffer_stats(answered_s))  # type: ignore[attr-defined]


def test_a_fifo_takes_bytes_as_they_cross_the_line() -> None:
    fifo = InputFifo(100, byte_s=0.01)
    taken, start = fifo.admit(bytes(150), 0.0)
    assert (len(taken), start, fifo.dropped_bytes) == (100, 0.0, 50)
    assert fifo.held(0.0) == 100
    assert fifo.held(0.205) == 80  # 20 bytes have crossed
    taken, start = fifo.admit(bytes(30), 0.205)
    assert (len(taken), start, fifo.dropped_bytes) == (20, pytest.approx(1.0), 60)
    assert fifo.held(1.2) == 0
    fifo.admit(bytes(5), 2.0)
    fifo.hold_until(3.0)  # a busy firmware takes them late
    assert fifo.held(2.9) == 5
    assert fifo.held(3.0) == 0


def test_a_fifo_without_line_rate_takes_each_write_up_to_its_capacity() -> None:
    fifo = InputFifo(10)
    assert len(fifo.admit(bytes(80), 1.0)[0]) == 10
    assert len(fifo.admit(bytes(8), 1.0)[0]) == 8  # taken at once: the next write fits again
    fifo.admit(bytes(8), 1.0)
    fifo.hold_until(2.0)  # unless the firmware is busy with it
    assert len(fifo.admit(bytes(8), 1.5)[0]) == 2


def test_an_output_queue_drops_whole_chunks_past_its_capacity() -> None:
    out = OutputQueue(10)
    assert out.put(0.0, bytes(6))
    assert not out.put(0.0, bytes(6))
    assert (out.held_bytes, out.dropped_bytes) == (6, 6)
    assert out.pop_due(0.0) == bytes(6)
    assert out.held_bytes == 0 and out.put(0.0, bytes(10))
