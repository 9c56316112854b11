"""The host side of a framed sensor stream (specs/framed-sensor-streams.md) on any serial port.

One `FramedLink` owns one port (a device path, a pty daemon's link or a ``graspio://`` URL,
921600 8N1 by default) and one `FrameDecoder`. Everything that arrives goes through one place,
`_feed`, whatever call is reading at the time:

- stream frames (PROXIMITY_FRAME, TACTILE_FRAME) go to a bounded queue in arrival order; when it
  is full the oldest frame is dropped and counted, so a slow reader loses the past, not the
  present, and each queued frame carries the number of frames missing before it;
- the reply a command waits for (PONG, INFO or the ACK of its TYPE) ends that wait; other replies
  are counted as unexpected (a late one from a command that timed out is never taken as the
  answer to a later one: what has already arrived is read before each command is sent);
- ERROR reports are kept (the last few) and logged.

The input buffer is never flushed: while a board streams, a flush would throw frames away. SEQ
gaps are counted by the codec's `SequenceTracker` over every frame from the board, since SEQ
counts every frame the board sends (§1), replies included. A SEQ repeated exactly is a
duplicate and dropped. A board that resets starts its SEQ at 0 again: its ERROR 4 (brown-out)
report sets a new baseline, and so does a jump back by half the SEQ space or more (a reset whose
report was lost), instead of counting thousands of lost frames.

Time comes from the injected clock only. A partial frame with no byte for ``idle_abandon_s``
(5 ms, §1) is abandoned; the idle time is judged only after a read that found the line empty,
so a caller that was away for a while does not abandon bytes that were waiting in the OS buffer.
Over USB adapters that batch packets every 16 ms (reliability.md §2.1) pass a longer one.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace

import serial
from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import (
    DeviceRejectedError,
    DeviceTimeoutError,
    DisconnectedError,
    PortNotOpenError,
    ProtocolError,
)
from graspio.drivers.interfaces import Clock, StreamStats
from graspio.drivers.serial_link import open_serial, serial_errors
from graspio.protocols.framed_messages import (
    Ack,
    AckStatus,
    BoardError,
    ErrorReport,
    MessageType,
)
from graspio.protocols.framed_stream import (
    FrameDecoder,
    SequenceTracker,
    StreamFrame,
    encode_frame,
)

__all__ = [
    "DEFAULT_BAUD",
    "IDLE_ABANDON_S",
    "RESPONSE_TIMEOUT_S",
    "FramedLink",
    "QueuedFrame",
]

_log = logging.getLogger(__name__)

DEFAULT_BAUD = 921600
MAX_BAUD = 12_000_000
MAX_QUEUE_FRAMES = 1_000_000
"""A stream frame queue bound: the queue holds every frame until read, so it must end."""
RESPONSE_TIMEOUT_S = 0.1
"""A board answers every command within 20 ms (§2); five times that is the default bound."""
IDLE_ABANDON_S = 0.005
"""A partial frame that gets no byte for this long is abandoned (§1)."""
_TIME_EPS_S = 1e-6  # time differences below this are none (the idle rule's 5 ms is 5000 of them)
_SEQ_BACKWARDS = 0x8000

_REPLY_OF: dict[int, int] = {
    MessageType.PING: MessageType.PONG,
    MessageType.GET_INFO: MessageType.INFO,
}
_STREAM_TYPES = (MessageType.PROXIMITY_FRAME, MessageType.TACTILE_FRAME)


@dataclass(frozen=True, slots=True)
class QueuedFrame:
    """A stream frame as it was taken off the line."""

    frame: StreamFrame
    timestamp_s: float
    """Host clock when the frame was decoded."""
    lost_frames: int
    """Frames missing before this one since the port opened: SEQ gaps on the line plus frames
    dropped from a full queue (always older ones), so two consecutive frames of one stream
    differ in ``lost_frames`` by exactly the frames missing between them."""


def _type_name(message_type: int) -> str:
    try:
        return MessageType(message_type).name
    except ValueError:
        return f"TYPE 0x{message_type:02X}"


class FramedLink:
    """Commands with bounded answers, and a queue of stream frames, on one serial port."""

    def __init__(
        self,
        port: str,
        *,
        baudrate: int = DEFAULT_BAUD,
        clock: Clock | None = None,
        response_timeout_s: float = RESPONSE_TIMEOUT_S,
        idle_abandon_s: float = IDLE_ABANDON_S,
        queue_frames: int = 1024,
        stream_types: Collection[int] = _STREAM_TYPES,
    ) -> None:
        self.port_name = port
        self.baudrate = checks.integral_in_range("baudrate", baudrate, 1, MAX_BAUD)
        self.response_timeout_s = checks.timeout_s("response_timeout_s", response_timeout_s)
        self.idle_abandon_s = checks.timeout_s("idle_abandon_s", idle_abandon_s)
        queue_frames = checks.integral_in_range("queue_frames", queue_frames, 1, MAX_QUEUE_FRAMES)
        self._clock: Clock = clock or REAL_CLOCK
        self._stream_types = frozenset(int(t) for t in stream_types)
        self._queue: deque[QueuedFrame] = deque()
        self._queue_frames = queue_frames
        self._lock = threading.RLock()
        self._port: serial.SerialBase | None = None
        self._start_afresh()

    def _start_afresh(self) -> None:
        self._decoder = FrameDecoder()
        self._tracker = SequenceTracker()
        self._queue.clear()
        self._seq_out = 0
        self._last_rx_s = float("-inf")
        self._awaiting: int | None = None  # the command TYPE whose answer is awaited
        self._reply: StreamFrame | None = None
        self.counts = _Counts()
        self.error_reports: deque[ErrorReport] = deque(maxlen=16)
        """The last ERROR reports, oldest first."""

    # -- port ----------------------------------------------------------------------------------

    @property
    def is_open(self) -> bool:
        return self._port is not None

    @property
    def clock(self) -> Clock:
        return self._clock

    def open(self) -> None:
        """Open the port; decoder, SEQ baseline, queue and counters start afresh."""
        with self._lock:
            if self._port is not None:
                return
            self._start_afresh()
            self._port = open_serial(
                self.port_name, baudrate=self.baudrate, timeout_s=self.response_timeout_s
            )

    def close(self) -> None:
        """Close the port (queued frames stay readable with `drain`). Idempotent."""
        with self._lock:
            port, self._port = self._port, None
            if port is not None:
                with self._io():
                    port.close()

    # -- commands ------------------------------------------------------------------------------

    def request(self, message_type: int, payload: bytes = b"") -> StreamFrame:
        """Send one command and return its answer (PONG, INFO or ACK status 0).

        Stream frames arriving meanwhile are queued. Raises `DeviceRejectedError` (``code`` =
        the ACK status) when the board refuses the command, `DeviceTimeoutError` when no answer
        comes within ``response_timeout_s``, `DisconnectedError` when the port dies.
        """
        name = _type_name(message_type)
        with self._lock:
            port = self._require_port()
            self._pump(0.0)  # whatever already arrived is not this command's answer
            frame = encode_frame(message_type, self._seq_out, payload)
            self._seq_out = (self._seq_out + 1) & 0xFFFF
            self._awaiting, self._reply = message_type, None
            try:
                with self._io():
                    port.write(frame)
                deadline = self._clock.now() + self.response_timeout_s
                while (reply := self._answer()) is None:
                    remaining = deadline - self._clock.now()
                    if remaining <= 0:
                        raise DeviceTimeoutError(
                            f"{name} to {self.port_name!r}: no answer within "
                            f"{self.response_timeout_s:.3g} s"
                        )
                    self._pump(remaining)
            finally:
                self._awaiting, self._reply = None, None
        if reply.type == MessageType.ACK:
            status = Ack.decode(reply.payload).status
            if status != AckStatus.OK:
                reason = status.name.lower().replace("_", " ")
                raise DeviceRejectedError(
                    f"{name} to {self.port_name!r} rejected: {reason}", status
                )
        return reply

    # -- stream --------------------------------------------------------------------------------

    def next_frame(self, timeout_s: float) -> QueuedFrame | None:
        """The oldest queued stream frame, waiting at most ``timeout_s`` for one to arrive (less
        when the board reports a reset meanwhile)."""
        with self._lock:
            self._require_port()
            deadline = self._clock.now() + max(0.0, timeout_s)
            resets = self.counts.board_resets
            while not self._queue:
                self._pump(max(0.0, deadline - self._clock.now()))
                if self._clock.now() >= deadline or self.counts.board_resets != resets:
                    break  # a board that reset has stopped streaming: no use waiting on
            return self._deliver(self._queue.popleft()) if self._queue else None

    def drain(self) -> list[QueuedFrame]:
        """Every queued stream frame, after taking in what the port has now (no waiting)."""
        with self._lock:
            if self._port is not None:
                self._pump(0.0)
            frames = [self._deliver(queued) for queued in self._queue]
            self._queue.clear()
            return frames

    def discard_queued(self) -> int:
        """Forget queued stream frames (stale ones from before a restart); returns how many."""
        with self._lock:
            count = len(self._queue)
            self._queue.clear()
            return count

    @property
    def queued(self) -> int:
        return len(self._queue)

    def stats(self, malformed_frames: int = 0) -> StreamStats:
        decoder, counts = self._decoder, self.counts
        return StreamStats(
            crc_errors=decoder.crc_errors,
            false_syncs=decoder.false_syncs,
            discarded_bytes=decoder.discarded_bytes,
            malformed_frames=malformed_frames,
            **asdict(counts),
        )

    # -- internals -----------------------------------------------------------------------------

    def _require_port(self) -> serial.SerialBase:
        if self._port is None:
            raise PortNotOpenError(f"{self.port_name!r} is not open")
        return self._port

    @contextmanager
    def _io(self) -> Iterator[None]:
        try:
            with serial_errors(self.port_name):
                yield
        except serial.SerialException as exc:
            # In-process ports raise errors that are graspio's and pyserial's at once (an
            # unpublished endpoint): to a driver that is the link going away.
            raise DisconnectedError(f"{self.port_name!r} went away: {exc}") from exc

    def _pump(self, wait_s: float) -> None:
        """Read what the port has, waiting at most ``wait_s`` for a first byte, and feed it."""
        port = self._require_port()
        clock = self._clock
        if self._decoder.buffered:
            # A partial frame: wake up in time to see whether the line went idle under it (a wait
            # the clock cannot resolve is none: 1000 s + 1e-13 s is 1000 s, for ever).
            until_idle = self._last_rx_s + self.idle_abandon_s - clock.now()
            wait_s = min(wait_s, until_idle if until_idle > _TIME_EPS_S else 0.0)
        with self._io():
            if wait_s > 0:
                current = port.timeout
                if current is None or wait_s < current or wait_s > 2 * current:
                    port.timeout = wait_s  # a reconfiguration costs syscalls: only when needed
                data = port.read(1)
                if data:
                    waiting = port.in_waiting
                    if waiting:
                        data += port.read(waiting)
            else:
                waiting = port.in_waiting
                data = port.read(waiting) if waiting else b""
        now = clock.now()
        if data:
            self._last_rx_s = now
            self._feed(data, now)
            return
        while self._decoder.buffered and now - self._last_rx_s >= self.idle_abandon_s - _TIME_EPS_S:
            dropped = self._decoder.abandon_partial()
            if dropped <= 0:
                break
            self.counts.abandoned_bytes += dropped
            self._feed(b"", now)  # a frame that began inside the abandoned one is found now

    def _feed(self, data: bytes, now: float) -> None:
        counts = self.counts
        for frame in self._decoder.feed(data):
            report = self._error_report(frame) if frame.type == MessageType.ERROR else None
            reset = report is not None and report.code == BoardError.BROWN_OUT
            if not self._track(frame.seq, reset):
                continue
            if frame.type in self._stream_types:
                self._enqueue(frame, now)
            elif report is not None:
                self.error_reports.append(report)
                counts.error_reports += 1
                counts.board_resets += reset
                _log.warning("%s: the board reports %s", self.port_name, report)
            elif self._is_answer(frame):
                self._reply = frame
            else:
                counts.unexpected_frames += 1

    def _track(self, seq: int, reset: bool) -> bool:
        """Count SEQ gaps; False for a duplicate, which is dropped."""
        counts, tracker = self.counts, self._tracker
        if reset:  # the board restarted its SEQ at power-up: a new baseline, nothing lost
            tracker.reset()
        elif seq == tracker.last:
            counts.duplicate_frames += 1
            return False
        gap = tracker.observe(seq)
        if gap >= _SEQ_BACKWARDS:  # jumped back: a restart whose report was lost
            counts.sequence_restarts += 1
            tracker.reset()
            tracker.observe(seq)
            gap = 0
        counts.lost_frames += gap
        return True

    def _enqueue(self, frame: StreamFrame, now: float) -> None:
        counts, queue = self.counts, self._queue
        counts.stream_frames += 1
        if len(queue) >= self._queue_frames:
            queue.popleft()
            counts.overflowed_frames += 1
        # Overflow drops are added on delivery: the ones after this frame's arrival are older.
        queue.append(QueuedFrame(frame, now, counts.lost_frames))

    def _deliver(self, queued: QueuedFrame) -> QueuedFrame:
        lost = queued.lost_frames + self.counts.overflowed_frames
        return replace(queued, lost_frames=lost)

    def _answer(self) -> StreamFrame | None:
        return self._reply

    def _is_answer(self, frame: StreamFrame) -> bool:
        awaiting = self._awaiting
        if awaiting is None or self._reply is not None:
            return False
        if frame.type == MessageType.ACK:
            try:
                ack = Ack.decode(frame.payload)
            except ProtocolError:
                return False
            # PING and GET_INFO are answered by an ACK only when refused.
            return ack.acked_type == awaiting and (
                awaiting not in _REPLY_OF or ack.status != AckStatus.OK
            )
        expected = _REPLY_OF.get(awaiting)
        return expected is not None and frame.type == expected

    def _error_report(self, frame: StreamFrame) -> ErrorReport | None:
        try:
            return ErrorReport.decode(frame.payload)
        except ProtocolError:
            return None


@dataclass(slots=True)
class _Counts:
    """The link's own counters (the decoder keeps the byte-level ones)."""

    stream_frames: int = 0
    lost_frames: int = 0
    overflowed_frames: int = 0
    duplicate_frames: int = 0
    sequence_restarts: int = 0
    board_resets: int = 0
    abandoned_bytes: int = 0
    unexpected_frames: int = 0
    error_reports: int = 0
