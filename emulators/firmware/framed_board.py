"""What both framed-stream boards share: command service, the streaming clock, SEQ and the line
(framed-sensor-streams.md §1-2). `proximity_board` and `tactile_pads` add their readings.

- Receiving: the codec's `FrameDecoder` with ``check_lengths=False``: every TYPE from the host
  may carry up to 1024 bytes for the false-sync bound and the CRC decides, so a CRC-valid
  GET_INFO with LEN 1 is a real, wrongly sized command and earns ACK 1 (§2). A partial frame that
  sees no byte for 5 ms is abandoned (the board's idle timer: an event of its own).
- A command runs `BoardTiming.command_latency_s` after it arrived (with wire timing, after the
  frames of its chunk up to it have crossed the line too); its reply is queued on the line then.
  Unknown TYPE: ACK 3; known TYPE, wrong LEN: ACK 1; START_STREAM rate outside 1..max_rate_hz:
  ACK 2; SET_CONFIG per board (2 bad value, 3 unknown key). STOP_STREAM when not streaming: ACK 0.
- Streaming runs on the board's own clock, integer microseconds: board time = ``t0_us`` + host
  seconds since ``start_s`` x 1e6 x (1 + ``clock_ppm`` 1e-6). Cycle k starts at anchor + floor(k
  1e6 / rate) us. START_STREAM starts the first cycle when it executes (its ACK goes first); while
  streaming it changes the rate from the next cycle, at the later of the last cycle + the new
  period and now. The plant is sampled and the configuration read at the cycle's start; a
  SET_CONFIG executed at or before a cycle's start applies to it. The frames go on the line
  `BoardTiming.acquisition_s` (a board may stagger them) after the cycle's start.
- STOP_STREAM: frames not yet started on the line, and cycles still being acquired, are dropped
  (their SEQ numbers are given to what is sent instead), then the ACK is queued: nothing of the
  stream follows it. Stream data already on the wire still arrives first.
- SEQ counts every frame the board sends (replies, stream frames, ERROR), from 0 at power-up and
  after a brown-out, wrapping 65535 -> 0.
- The line: with ``wire_timing`` (the default in both profiles: the line's limit is part of what
  a host must cope with, §0's 80 % warning) frames leave one after another at 10 bits a byte at
  ``baud`` and each is delivered whole when its last byte has crossed. The transmit buffer holds
  about one cycle: a cycle whose start finds more than one cycle's bytes still waiting is skipped
  (not sampled, no SEQ used) and the next cycle that goes out is preceded by ERROR 2 "stream rate
  not kept" with detail = cycles skipped (saturating at 65535). Without wire timing frames leave
  when ready and nothing is skipped.
- Bounds: the receive path holds at most `INPUT_CAPACITY` bytes the board has not taken (a
  chunk is held until it has crossed the line and its commands have run; without wire timing at
  most that many at one instant), the transmit buffer at most `OUTPUT_CAPACITY` bytes not yet on
  the line. Past them bytes are dropped and counted (`buffer_stats`); a frame that does not fit
  is not sent and uses no SEQ. Both are four of the largest frames (`MAX_FRAME_BYTES`, §1), so
  no legitimate exchange comes near them.
- `brown_out` resets the board (stream off, defaults, SEQ 0, a frame mid-line cut short, commands
  ignored for `BoardTiming.boot_s`), then it sends ERROR 4; `inject_error` sends any ERROR frame.
"""

from __future__ import annotations

import math
import struct
from collections import deque
from dataclasses import dataclass, replace

from graspio.emulators.device import BufferStats, InputFifo
from graspio.emulators.firmware.framed_line import OUTPUT_CAPACITY, Line
from graspio.emulators.timing import FAST_FACTOR, select_profile
from graspio.protocols.framed_messages import Ack, AckStatus, BoardError, ErrorReport, Info
from graspio.protocols.framed_messages import MessageType as Mt
from graspio.protocols.framed_stream import (
    MAX_FRAME_BYTES,
    OVERHEAD_BYTES,
    FrameDecoder,
    length_allowed,
)

DEFAULT_BAUD = 921600
BITS_PER_BYTE = 10  # 8N1
IDLE_ABANDON_S = 0.005
INPUT_CAPACITY = 4 * MAX_FRAME_BYTES
__all__ = [  # Line is re-exported: tests and boards name it here
    "INPUT_CAPACITY",
    "OUTPUT_CAPACITY",
    "BoardSettings",
    "BoardTiming",
    "FramedBoard",
    "Line",
]
_COMMANDS = frozenset({Mt.PING, Mt.GET_INFO, Mt.START_STREAM, Mt.STOP_STREAM, Mt.SET_CONFIG})


@dataclass(frozen=True, slots=True)
class BoardTiming:
    """One profile's durations (s): a command's last byte to its reply queued; a cycle's start to
    its (first) frame ready; a brown-out to the board answering again."""

    name: str
    command_latency_s: float
    acquisition_s: float
    boot_s: float

    def fast(self) -> BoardTiming:
        """The same board with every duration / `FAST_FACTOR` (stream rates are as commanded)."""
        f = FAST_FACTOR
        return replace(
            self,
            name="fast",
            command_latency_s=self.command_latency_s / f,
            acquisition_s=self.acquisition_s / f,
            boot_s=self.boot_s / f,
        )


def timing_profile(timing: str | BoardTiming, reference: BoardTiming) -> BoardTiming:
    profiles = {"reference": reference, "fast": reference.fast()}
    return select_profile(timing, profiles, BoardTiming)


@dataclass(frozen=True, slots=True)
class BoardSettings:
    """Knobs of the board and its line. ``clock_ppm``: how fast the board's clock runs against
    the host's; ``t0_us``: board time at ``start_s`` (set it near 2**32 to see t_us wrap)."""

    baud: int = DEFAULT_BAUD
    wire_timing: bool = True
    clock_ppm: float = 0.0
    t0_us: int = 0
    firmware: tuple[int, int, int] = (1, 0, 0)


Reading = tuple[float, int, bytes]
"""A frame a cycle produces: (delay after the cycle's start in s, TYPE, payload)."""


class FramedBoard:
    """A framed-stream board as a `ByteDevice`. Subclasses give `board_id`, `max_rate_hz`, the
    INFO board bytes, the SET_CONFIG keys, the cycle's frames and their size."""

    board_id: int
    max_rate_hz: int

    def __init__(
        self, timing: BoardTiming, start_s: float, serial_number: int, settings: BoardSettings
    ) -> None:
        if settings.baud <= 0:
            raise ValueError(f"baud {settings.baud} must be positive")
        if not 0 <= serial_number <= 0xFFFFFFFF:
            raise ValueError(f"serial number {serial_number} does not fit 32 bits")
        self.timing = timing
        self.settings = settings
        self.serial_number = serial_number
        self._start_s = start_s
        self._byte_s = BITS_PER_BYTE / settings.baud if settings.wire_timing else 0.0
        self._line = Line(self._byte_s)
        self._input = InputFifo(INPUT_CAPACITY, self._byte_s)
        self.receiver = FrameDecoder(check_lengths=False)
        self._last_rx_s = float("-inf")
        self._commands: deque[tuple[float, int, bytes]] = deque()
        self._acquiring: list[tuple[float, int, bytes]] = []
        self._boot_until_s: float | None = None
        self.rate_hz: int | None = None
        self._anchor_us = self._cycle_index = 0
        self._last_cycle_us: int | None = None
        self._skipped = 0
        self.skipped_cycles = 0
        """Cycles the line could not carry since power-up (each also reported by ERROR 2)."""

    @property
    def line_baud(self) -> int:
        """The board's UART rate (``settings.baud``, 921600 by default)."""
        return self.settings.baud

    # -- hooks ----------------------------------------------------------------------------------

    def reset_config(self) -> None:
        """Back to the defaults of §3 / §4 (power-up, brown-out)."""
        raise NotImplementedError

    def set_config(self, key: int, value: int) -> AckStatus:
        """Apply SET_CONFIG (from the next cycle) or refuse it: 2 bad value, 3 unknown key."""
        raise NotImplementedError

    def info_bytes(self) -> bytes:
        raise NotImplementedError

    def cycle(self, t_s: float, t_us: int) -> list[Reading]:
        """Sample the world at host time ``t_s`` (board time ``t_us``, already wrapped)."""
        raise NotImplementedError

    def cycle_bytes(self) -> int:
        """The line bytes of one cycle's frames under the current configuration."""
        raise NotImplementedError

    # -- the board's clock ----------------------------------------------------------------------

    @property
    def streaming(self) -> bool:
        return self.rate_hz is not None

    def board_us(self, t_s: float) -> float:
        """Board time (us, not wrapped) at host time ``t_s``."""
        scale = 1e6 * (1.0 + self.settings.clock_ppm * 1e-6)
        return self.settings.t0_us + (t_s - self._start_s) * scale

    def host_s(self, board_us: float) -> float:
        scale = 1e6 * (1.0 + self.settings.clock_ppm * 1e-6)
        return self._start_s + (board_us - self.settings.t0_us) / scale

    def _next_cycle_us(self) -> int:
        rate = self.rate_hz or 1
        return self._anchor_us + self._cycle_index * 1_000_000 // rate

    # -- ByteDevice -----------------------------------------------------------------------------

    def advance_to(self, now_s: float) -> None:
        while (event := self._next_internal()) is not None and event[0] <= now_s:
            self._run(*event)

    def receive(self, data: bytes, now_s: float) -> None:
        self.advance_to(now_s)
        if self._boot_until_s is not None or not data:
            return  # a board in reset hears nothing
        data, start_s = self._input.admit(data, now_s)
        if not data:
            return
        self._last_rx_s = now_s
        crossed = 0
        for frame in self.receiver.feed(data):
            crossed += OVERHEAD_BYTES + len(frame.payload)
            self._queue_command(start_s + crossed * self._byte_s, frame.type, frame.payload)
        if self._commands:
            self._input.hold_until(self._commands[-1][0])  # taken when its commands run

    def read_output(self, now_s: float) -> bytes:
        self.advance_to(now_s)
        return self._line.pop_due(now_s)

    def buffer_stats(self, now_s: float) -> BufferStats:
        return BufferStats.of(self._input, self._line, now_s)

    def next_event_s(self) -> float | None:
        internal = self._next_internal()
        times = [self._line.next_done_s(), None if internal is None else internal[0]]
        return min((t for t in times if t is not None), default=None)

    # -- fault injection ------------------------------------------------------------------------

    def brown_out(self, now_s: float) -> None:
        """The supply dips at ``now_s``: the board resets, then reports ERROR 4 when it is back."""
        self.advance_to(now_s)
        self._line.cut(now_s)
        self.receiver.reset()
        self._input.clear()
        self._commands.clear()
        self._stop()
        self.reset_config()
        self._boot_until_s = now_s + self.timing.boot_s

    def inject_error(self, code: int, detail: int, now_s: float) -> None:
        """Send an ERROR frame (§2 codes, e.g. 1 ADC overrun, 3 sensor lost) at ``now_s``."""
        self.advance_to(now_s)
        self._line.send(now_s, Mt.ERROR, ErrorReport(BoardError(code), detail).encode())

    # -- events ---------------------------------------------------------------------------------

    def _next_internal(self) -> tuple[float, int] | None:
        """(time, kind) of the next thing the board does by itself; ties run in kind order."""
        candidates: list[tuple[float, int]] = []
        if self.receiver.buffered:
            candidates.append((self._last_rx_s + IDLE_ABANDON_S, 0))
        if self._commands:
            candidates.append((self._commands[0][0], 1))
        if self._acquiring:
            candidates.append((self._acquiring[0][0], 2))
        if self.rate_hz is not None:
            candidates.append((self.host_s(self._next_cycle_us()), 3))
        if self._boot_until_s is not None:
            candidates.append((self._boot_until_s, 4))
        return min(candidates, default=None)

    def _run(self, t_s: float, kind: int) -> None:
        if kind == 0:
            self.receiver.abandon_partial()
            for frame in self.receiver.feed(b""):
                self._queue_command(t_s, frame.type, frame.payload)
        elif kind == 1:
            _, type_, payload = self._commands.popleft()
            self._execute(t_s, type_, payload)
        elif kind == 2:
            _, type_, payload = self._acquiring.pop(0)
            self._line.send(t_s, type_, payload, stream=True)
        elif kind == 3:
            self._run_cycle(t_s)
        else:
            self._boot_until_s = None
            self._line.send(t_s, Mt.ERROR, ErrorReport(BoardError.BROWN_OUT, 0).encode())

    def _queue_command(self, arrived_s: float, type_: int, payload: bytes) -> None:
        at_s = arrived_s + self.timing.command_latency_s
        if self._commands:
            at_s = max(at_s, self._commands[-1][0])  # one command after another
        self._commands.append((at_s, type_, payload))

    def _run_cycle(self, t_s: float) -> None:
        cycle_us = self._next_cycle_us()
        self._last_cycle_us = cycle_us
        self._cycle_index += 1
        if self._line.waiting_s(t_s) > self.cycle_bytes() * self._byte_s:
            self._skipped += 1
            self.skipped_cycles += 1
            return
        if self._skipped:
            report = ErrorReport(BoardError.RATE_NOT_KEPT, min(self._skipped, 0xFFFF))
            self._line.send(t_s, Mt.ERROR, report.encode())
            self._skipped = 0
        readings = self.cycle(t_s, cycle_us & 0xFFFFFFFF)
        self._acquiring.extend((t_s + delay, type_, payload) for delay, type_, payload in readings)
        self._acquiring.sort(key=lambda reading: reading[0])

    def _stop(self) -> None:
        self.rate_hz = self._last_cycle_us = None
        self._acquiring.clear()
        self._skipped = 0

    def _ack(self, t_s: float, type_: int, status: AckStatus) -> None:
        self._line.send(t_s, Mt.ACK, Ack(type_, status).encode())

    def _execute(self, t_s: float, type_: int, payload: bytes) -> None:
        if type_ not in _COMMANDS:
            self._ack(t_s, type_, AckStatus.UNSUPPORTED)
        elif not length_allowed(type_, len(payload)):
            self._ack(t_s, type_, AckStatus.BAD_LENGTH)
        elif type_ == Mt.PING:
            self._line.send(t_s, Mt.PONG, payload)
        elif type_ == Mt.GET_INFO:
            fw = self.settings.firmware
            info = Info(self.board_id, fw, self.serial_number, self.info_bytes())
            self._line.send(t_s, Mt.INFO, info.encode())
        elif type_ == Mt.START_STREAM:
            (rate,) = struct.unpack("<H", payload)
            if not 1 <= rate <= self.max_rate_hz:
                self._ack(t_s, type_, AckStatus.BAD_VALUE)
                return
            self._ack(t_s, type_, AckStatus.OK)
            now_us = math.ceil(self.board_us(t_s))
            last = self._last_cycle_us
            self._anchor_us = now_us if last is None else max(last + 1_000_000 // rate, now_us)
            self.rate_hz, self._cycle_index = rate, 0
        elif type_ == Mt.STOP_STREAM:
            self._line.withdraw_stream(t_s)
            self._stop()
            self._ack(t_s, type_, AckStatus.OK)
        else:
            key, value = struct.unpack("<BH", payload)
            self._ack(t_s, type_, self.set_config(key, value))
