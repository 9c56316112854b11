"""What a host serves: a byte-level device with time passed in (the pyvisa-sim `Device` idea).

A host (pty daemon, in-process serial port) owns the time source and calls, in order:
``advance_to(now)`` to bring the firmware up to date, ``receive(data, now)`` with the bytes a
client wrote, and ``read_output(now)`` for the bytes due by then. ``next_event_s()`` says when
the device next has something to do on its own (output falling due, a stream sample), so a host
can sleep until then instead of polling; ``None`` means "only when bytes arrive".

Every serial emulator bounds what it holds, as a UART's FIFO and the driver buffer in front of it
do: `InputFifo` holds at most ``capacity`` bytes the firmware has not taken yet, `OutputQueue`
at most ``capacity`` bytes not yet collected by the host. Past a bound the bytes are dropped and
counted (a receive overrun, a full transmit buffer), never queued, so a client that writes faster
than the line cannot grow the daemon's memory or push its replies seconds into the future.
`BufferStats` reports both sides the same way for every device.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Protocol


class ByteDevice(Protocol):
    def advance_to(self, now_s: float) -> None:
        """Run the firmware up to ``now_s`` (seconds on the host's clock)."""
        ...

    def receive(self, data: bytes, now_s: float) -> None:
        """Bytes from the client arrived at ``now_s``."""
        ...

    def read_output(self, now_s: float) -> bytes:
        """Bytes the device has sent by ``now_s`` (removed from its queue)."""
        ...

    def next_event_s(self) -> float | None:
        """The next time the device acts on its own, or None if it only answers."""
        ...


class HeldBytes(Protocol):
    """One bounded side of a line (`InputFifo`, `ReceiveRing`, `OutputQueue`, a firmware's
    transmit line): its bound, what it has dropped, and what it holds at a time."""

    @property
    def capacity(self) -> int: ...

    @property
    def dropped_bytes(self) -> int: ...

    def held(self, now_s: float) -> int: ...


@dataclass(frozen=True, slots=True)
class BufferStats:
    """What a device holds on each side of its line, against its bounds (bytes)."""

    input_bytes: int
    input_capacity: int
    input_dropped: int
    output_bytes: int
    output_capacity: int
    output_dropped: int

    @classmethod
    def of(cls, rx: HeldBytes, out: HeldBytes, now_s: float) -> BufferStats:
        """The stats of a receive side and a transmit side at ``now_s``: every firmware's
        ``buffer_stats`` reads its two buffers the same way."""
        return cls(
            rx.held(now_s),
            rx.capacity,
            rx.dropped_bytes,
            out.held(now_s),
            out.capacity,
            out.dropped_bytes,
        )


class BoundedDevice(Protocol):
    def buffer_stats(self, now_s: float) -> BufferStats:
        """Bytes held and dropped so far, on each side, at ``now_s``."""
        ...


class InputFifo:
    """A receive path that holds at most ``capacity`` bytes the firmware has not taken yet.

    Bytes written at ``now_s`` cross the line one after another, ``byte_s`` each (0: a link with
    no line rate, such as USB CDC), from when the line is next free, and each is taken when it
    has crossed. A firmware that is busy says so with `hold_until`: then the whole chunk stays
    held until then (overstating the fill by at most one chunk, which errs towards dropping,
    never towards growing). A link with no line rate and a firmware that answers at once takes
    each write whole up to ``capacity`` bytes (a lock-step client may trade many requests and
    replies at one instant). What does not fit is dropped and counted in ``dropped_bytes``, as a
    UART overrun loses it.
    """

    def __init__(self, capacity: int, byte_s: float = 0.0) -> None:
        if capacity < 1:
            raise ValueError(f"FIFO capacity {capacity} must be at least one byte")
        if not (math.isfinite(byte_s) and byte_s >= 0):
            raise ValueError(f"byte time {byte_s} must be finite and >= 0")
        self.capacity = capacity
        self.byte_s = byte_s
        self.dropped_bytes = 0
        # [admitted_s, start_s, until_s, count, busy]: bytes taken one a byte time from start_s,
        # or (busy) all at until_s
        self._runs: deque[list[float]] = deque()
        self._held = 0
        self._line_free_s = -math.inf

    def held(self, now_s: float) -> int:
        """Bytes admitted and not yet taken at ``now_s``."""
        runs = self._runs
        while runs and runs[0][2] <= now_s:
            self._held -= int(runs.popleft()[3])
        if not runs or runs[0][4] or not self.byte_s or runs[0][0] >= now_s:
            return self._held
        _, start_s, _, count, _ = runs[0]
        crossed = math.floor((now_s - start_s) / self.byte_s + 1e-9)
        return self._held - min(max(crossed, 0), int(count))

    def admit(self, data: bytes, now_s: float) -> tuple[bytes, float]:
        """The bytes of ``data`` there is room for at ``now_s`` (a prefix: the rest are dropped
        and counted) and when the first of them starts to cross the line (s): byte ``k`` of them
        has crossed at that time + (k + 1) x ``byte_s``."""
        room = self.capacity - self.held(now_s)
        taken = data[: max(room, 0)]
        self.dropped_bytes += len(data) - len(taken)
        start_s = max(self._line_free_s, now_s)
        if taken:
            self._line_free_s = start_s + len(taken) * self.byte_s
            self._runs.append([now_s, start_s, self._line_free_s, len(taken), 0])
            self._held += len(taken)
        return taken, start_s

    def hold_until(self, until_s: float) -> None:
        """The firmware takes the last admitted chunk no earlier than ``until_s`` (it is busy)."""
        if self._runs and until_s > self._runs[-1][2]:
            self._runs[-1][2] = until_s
            self._runs[-1][4] = 1

    def line_free_s(self) -> float:
        """When the last admitted byte has crossed the line."""
        return self._line_free_s

    def clear(self) -> None:
        """Power lost: what the FIFO held is gone (the drop count is kept)."""
        self._runs.clear()
        self._held = 0


class ReceiveRing:
    """A firmware's own receive ring buffer, taken one byte at a time: each byte waits with the
    time it has crossed the line (``byte_s`` each, from ``now_s``) until the firmware takes it;
    a byte that finds ``capacity`` waiting is lost and counted in ``dropped_bytes``."""

    def __init__(self, capacity: int, byte_s: float) -> None:
        if capacity < 1:
            raise ValueError(f"ring capacity {capacity} must be at least one byte")
        self.capacity = capacity
        self.byte_s = byte_s
        self.dropped_bytes = 0
        self._bytes: deque[tuple[float, int]] = deque()

    def push(self, data: bytes, now_s: float) -> None:
        room = self.capacity - len(self._bytes)
        taken = data[: max(room, 0)]  # once full it stays full for the rest of this write
        self.dropped_bytes += len(data) - len(taken)
        byte_s = self.byte_s
        self._bytes.extend((now_s + (k + 1) * byte_s, b) for k, b in enumerate(taken))

    def peek(self) -> tuple[float, int]:
        """(time it has arrived, byte) of the oldest waiting byte."""
        return self._bytes[0]

    def pop(self) -> tuple[float, int]:
        return self._bytes.popleft()

    def clear(self) -> None:
        self._bytes.clear()

    def held(self, now_s: float) -> int:
        """Bytes waiting for the firmware (crossed or not: the ring holds them either way)."""
        return len(self._bytes)

    def __len__(self) -> int:
        return len(self._bytes)


DEFAULT_OUTPUT_CAPACITY = 4096


class OutputQueue:
    """Bytes a device has produced, each chunk released at its own time; at most ``capacity``
    bytes held until the host collects them. A chunk that does not fit is dropped whole and
    counted in ``dropped_bytes`` (the firmware's transmit buffer was full)."""

    def __init__(self, capacity: int = DEFAULT_OUTPUT_CAPACITY) -> None:
        if capacity < 1:
            raise ValueError(f"output capacity {capacity} must be at least one byte")
        self.capacity = capacity
        self.dropped_bytes = 0
        self.held_bytes = 0
        self._chunks: deque[tuple[float, bytes]] = deque()

    def put(self, ready_s: float, data: bytes) -> bool:
        """Queue ``data`` for ``ready_s``; False if it was dropped for want of room."""
        if self.held_bytes + len(data) > self.capacity:
            self.dropped_bytes += len(data)
            return False
        self._chunks.append((ready_s, data))
        self.held_bytes += len(data)
        return True

    def pop_due(self, now_s: float) -> bytes:
        out = bytearray()
        chunks = self._chunks
        while chunks and chunks[0][0] <= now_s:
            out += chunks.popleft()[1]
        self.held_bytes -= len(out)
        return bytes(out)

    def held(self, now_s: float) -> int:
        """Bytes queued and not yet collected (due or not)."""
        return self.held_bytes

    def next_ready_s(self) -> float | None:
        return self._chunks[0][0] if self._chunks else None

    def last_ready_s(self) -> float | None:
        return self._chunks[-1][0] if self._chunks else None

    def clear(self) -> None:
        self._chunks.clear()
        self.held_bytes = 0

    def __len__(self) -> int:
        return len(self._chunks)


class WireTiming:
    """Serial line timing: 10 bits a byte (8N1) at ``baud``.

    A reply starts no earlier than the request could have crossed the line (its first byte seen
    at ``request_start_s``, then ``len(request)`` byte times) and is complete when its own bytes
    have crossed (specs/README.md, Robotiq "Wire-time emulation").
    """

    def __init__(self, baud: int) -> None:
        if baud <= 0:
            raise ValueError(f"baud {baud} must be positive")
        self.baud = baud
        self.byte_s = 10.0 / baud
        self._line_free_s = float("-inf")

    def reply_ready_s(self, request_start_s: float, request_bytes: int, reply_bytes: int) -> float:
        start = max(request_start_s + request_bytes * self.byte_s, self._line_free_s)
        ready = start + reply_bytes * self.byte_s
        self._line_free_s = ready
        return ready
