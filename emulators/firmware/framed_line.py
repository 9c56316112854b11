"""A framed-stream board's UART transmit side (framed-sensor-streams.md §1): frames in order,
each started when the line is free, SEQ given at queueing; a transmit buffer of
`OUTPUT_CAPACITY` bytes not yet on the line, past which a frame is dropped and counted."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from graspio.protocols.framed_stream import MAX_FRAME_BYTES, OVERHEAD_BYTES, encode_frame

OUTPUT_CAPACITY = 4 * MAX_FRAME_BYTES


@dataclass(slots=True)
class _Chunk:
    earliest_s: float
    type: int
    payload: bytes
    stream: bool
    seq: int = 0
    start_s: float = 0.0
    done_s: float = 0.0
    data: bytes = field(default=b"")


class Line:
    """The board's UART: frames in order, each started when the line is free, SEQ given at
    queueing and handed back by `withdraw_stream` for frames that never started."""

    def __init__(self, byte_s: float, capacity: int = OUTPUT_CAPACITY) -> None:
        self.byte_s = byte_s
        self.capacity = capacity
        self.dropped_bytes = 0
        self._chunks: deque[_Chunk] = deque()
        self._free_s = float("-inf")  # when the last queued frame's last byte is out
        self._sent_free_s = float("-inf")  # the same for frames already delivered
        self.next_seq = 0

    def send(self, earliest_s: float, type_: int, payload: bytes, stream: bool = False) -> None:
        """Queue a frame, or drop it (counted, no SEQ used) if the transmit buffer is full."""
        size = OVERHEAD_BYTES + len(payload)
        if self.backlog_bytes(earliest_s) + size > self.capacity:
            self.dropped_bytes += size
            return
        self._schedule(_Chunk(earliest_s, type_, payload, stream))

    def backlog_bytes(self, t_s: float) -> int:
        """Bytes queued but not yet on the line at ``t_s`` (the transmit buffer's fill)."""
        if not self.byte_s:
            return 0
        return math.ceil(self.waiting_s(t_s) / self.byte_s - 1e-9)

    def held(self, now_s: float) -> int:
        """The transmit buffer's fill at ``now_s`` (`backlog_bytes`), for `BufferStats`."""
        return self.backlog_bytes(now_s)

    def _schedule(self, chunk: _Chunk) -> None:
        chunk.seq, self.next_seq = self.next_seq, (self.next_seq + 1) & 0xFFFF
        chunk.data = encode_frame(chunk.type, chunk.seq, chunk.payload)
        chunk.start_s = max(chunk.earliest_s, self._free_s)
        chunk.done_s = self._free_s = chunk.start_s + len(chunk.data) * self.byte_s
        self._chunks.append(chunk)

    def waiting_s(self, t_s: float) -> float:
        """How long from ``t_s`` the line stays busy with what is queued."""
        return max(self._free_s - t_s, 0.0)

    def withdraw_stream(self, t_s: float) -> None:
        """Drop the stream frames that have not started by ``t_s``; what else waits keeps its
        place and takes the SEQ numbers from the first frame that had not started."""
        started = [c for c in self._chunks if c.start_s <= t_s]
        pending = list(self._chunks)[len(started) :]
        if not any(c.stream for c in pending):
            return
        self._chunks = deque(started)
        self._free_s = started[-1].done_s if started else self._sent_free_s
        self.next_seq = pending[0].seq
        for chunk in pending:
            if not chunk.stream:
                self._schedule(chunk)

    def cut(self, t_s: float) -> None:
        """Power lost at ``t_s``: the frame on the wire stops short, the rest never leaves."""
        kept: deque[_Chunk] = deque()
        for chunk in self._chunks:
            if chunk.done_s <= t_s:
                kept.append(chunk)
            elif chunk.start_s < t_s:
                sent = int((t_s - chunk.start_s) / self.byte_s) if self.byte_s else 0
                chunk.data, chunk.done_s = chunk.data[:sent], t_s
                kept.append(chunk)
        self._chunks = kept
        self._free_s = max(t_s, self._sent_free_s)
        self.next_seq = 0

    def pop_due(self, now_s: float) -> bytes:
        out = bytearray()
        while self._chunks and self._chunks[0].done_s <= now_s:
            chunk = self._chunks.popleft()
            self._sent_free_s = chunk.done_s
            out += chunk.data
        return bytes(out)

    def next_done_s(self) -> float | None:
        return self._chunks[0].done_s if self._chunks else None
