"""What the proximity board and the tactile pad controller share: the lifecycle on a `FramedLink`
and bounded, in-order reads of their stream (specs/framed-sensor-streams.md).

``open`` checks the board's identity (GET_INFO) and quiets a stream a previous session may have
left running; ``configure`` sends the board's SET_CONFIGs; ``activate`` starts the stream
(START_STREAM); ``deactivate`` stops it (STOP_STREAM: no frame follows its ACK, and the frames
before it stay readable); ``close`` stops it and closes the port. Nothing here moves anything:
the boards only sense.

Each stream frame is delivered once, in the order it arrived: `read` waits for the next one
(bounded), `read_all` takes what has arrived without waiting. Line trouble (garbage, CRC
errors, lost frames, a payload that breaks its layout) is counted in `stats`, never raised from
a read; a board that goes silent is a `DeviceTimeoutError`, a port that dies a
`DisconnectedError`.
"""

from __future__ import annotations

import logging
from abc import abstractmethod
from collections.abc import Callable
from typing import ClassVar, Generic, Self, TypeVar

from graspio.drivers import checks
from graspio.drivers.errors import (
    DeviceFaultError,
    DeviceTimeoutError,
    GraspioError,
    LifecycleError,
    ProtocolError,
)
from graspio.drivers.framed_link import (
    DEFAULT_BAUD,
    IDLE_ABANDON_S,
    RESPONSE_TIMEOUT_S,
    FramedLink,
    QueuedFrame,
)
from graspio.drivers.interfaces import Clock, LifecycleState, StreamStats
from graspio.drivers.lifecycle import LifecycleMachine
from graspio.protocols.framed_messages import (
    BoardError,
    ErrorReport,
    Info,
    MessageType,
    set_config,
    start_stream,
)

__all__ = ["BITS_PER_BYTE", "LINE_LOAD_WARNING", "FramedBoard"]

_log = logging.getLogger(__name__)

BITS_PER_BYTE = 10  # 8N1: start bit, eight data bits, stop bit
LINE_LOAD_WARNING = 0.8
"""Warn when a stream needs more than this share of the line (spec preamble)."""

SampleT = TypeVar("SampleT")


class FramedBoard(Generic[SampleT]):
    """A streaming board on one serial port; subclasses say what its frames mean."""

    BOARD_ID: ClassVar[int]
    KIND: ClassVar[str]
    STREAM_TYPE: ClassVar[int]
    DEFAULT_MAX_RATE_HZ: ClassVar[int]

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None,
        baudrate: int = DEFAULT_BAUD,
        rate_hz: int,
        response_timeout_s: float = RESPONSE_TIMEOUT_S,
        idle_abandon_s: float = IDLE_ABANDON_S,
        queue_frames: int = 1024,
    ) -> None:
        self._link = FramedLink(
            port,
            baudrate=baudrate,
            clock=clock,
            response_timeout_s=response_timeout_s,
            idle_abandon_s=idle_abandon_s,
            queue_frames=queue_frames,
            stream_types=(self.STREAM_TYPE,),
        )
        self._rate_hz = self._check_rate(rate_hz, self.DEFAULT_MAX_RATE_HZ)
        self._max_rate_hz = self.DEFAULT_MAX_RATE_HZ
        self._life = LifecycleMachine(f"the {self.KIND}")
        self._info: Info | None = None
        self._malformed = 0
        self._resets_seen = 0

    # -- what a board adds ---------------------------------------------------------------------

    @abstractmethod
    def _decode(self, queued: QueuedFrame) -> SampleT:
        """The sample of one stream frame; raises `ProtocolError` for a broken payload."""

    @abstractmethod
    def _apply_config(self) -> None:
        """Send the board's SET_CONFIGs (validated before anything is sent)."""

    @abstractmethod
    def bytes_per_cycle(self) -> int:
        """Stream bytes a cycle puts on the line with the present configuration."""

    @abstractmethod
    def _read_info(self, info: Info) -> int:
        """Keep the board-specific INFO bytes; return the board's max_rate_hz."""

    def _delivered(self, sample: SampleT) -> None:
        """Called once per sample handed to the caller, in order."""

    # -- lifecycle -----------------------------------------------------------------------------

    @property
    def lifecycle_state(self) -> LifecycleState:
        return self._life.state

    @property
    def port(self) -> str:
        return self._link.port_name

    @property
    def info(self) -> Info:
        """The board's INFO, read by `open` (no I/O)."""
        if self._info is None:
            # The same words as `LifecycleMachine.require_open`: it was never opened.
            raise LifecycleError(f"the {self.KIND} is closed: call open() before reading its info")
        return self._info

    def open(self) -> None:
        """Open the port, check the board's identity (GET_INFO) and stop a stream left running.
        Nothing is configured yet."""
        if not self._life.is_(LifecycleState.CLOSED):
            return
        link = self._link
        link.open()
        try:
            info = Info.decode(link.request(MessageType.GET_INFO).payload)
            if info.board_id != self.BOARD_ID:
                raise ProtocolError(
                    f"{link.port_name!r} is board 0x{info.board_id:02X}, not a {self.KIND} "
                    f"(0x{self.BOARD_ID:02X})"
                )
            self._max_rate_hz = self._read_info(info)
            link.request(MessageType.STOP_STREAM)  # a previous session may have left it streaming
            link.discard_queued()
            self._resets_seen = link.counts.board_resets
        except GraspioError:
            link.close()
            raise
        self._info = info
        self._life.advance(LifecycleState.OPEN)

    def configure(self) -> None:
        """Send the configuration (SET_CONFIG) to the board."""
        self._configure_with(self._apply_config)

    def _configure_with(self, send: Callable[[], None]) -> None:
        """Refuse outside open/configured, then ``send`` the SET_CONFIGs. Subclasses check
        their new values before and store them only after: a refused call changes nothing."""
        # A lifecycle step before activate(), refused while streaming (the set_* methods change
        # one setting then; deactivate() first to configure anew).
        self._life.require(LifecycleState.OPEN, LifecycleState.CONFIGURED, action="configure()")
        send()
        self._life.advance(LifecycleState.CONFIGURED)

    def activate(self, rate_hz: int | None = None) -> None:
        """Start the stream (START_STREAM) at ``rate_hz`` (default: the constructor's)."""
        rate = self._rate_hz if rate_hz is None else rate_hz
        if not self._life.is_(LifecycleState.CLOSED):
            self._check_rate(rate, self._max_rate_hz)  # before configure sends anything
        if self._life.is_(LifecycleState.OPEN):
            self.configure()
        self._life.check_advance(LifecycleState.ACTIVE)
        self.set_rate(rate, start=True)
        self._life.advance(LifecycleState.ACTIVE)

    def set_rate(self, rate_hz: int, *, start: bool = False) -> None:
        """Change the stream rate; while streaming the board switches at once (START_STREAM)."""
        self._life.require_open("set_rate()")
        rate_hz = self._check_rate(rate_hz, self._max_rate_hz)
        self._line_load(rate_hz)
        if start or self._life.is_(LifecycleState.ACTIVE):
            self._link.request(MessageType.START_STREAM, start_stream(rate_hz))
        self._rate_hz = rate_hz

    def deactivate(self) -> None:
        """Stop the stream (STOP_STREAM); frames sent before it stay readable."""
        if self._life.is_(LifecycleState.ACTIVE):
            self._link.request(MessageType.STOP_STREAM)
            self._life.advance(LifecycleState.CONFIGURED)

    def close(self) -> None:
        """Stop the stream if it runs and close the port. Safe to call twice."""
        if self._life.is_(LifecycleState.CLOSED):
            return
        try:
            if self._life.is_(LifecycleState.ACTIVE):
                self._link.request(MessageType.STOP_STREAM)
        except GraspioError:
            pass  # the board or the port is gone: nothing more can be told to it
        finally:
            self._life.advance(LifecycleState.CLOSED)
            self._link.close()

    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # -- reading -------------------------------------------------------------------------------

    @property
    def rate_hz(self) -> int:
        return self._rate_hz

    @property
    def read_timeout_s(self) -> float:
        """The default bound of `read`: two stream periods plus the reply bound."""
        return 2.0 / self._rate_hz + self._link.response_timeout_s

    @property
    def stats(self) -> StreamStats:
        return self._link.stats(self._malformed)

    @property
    def board_errors(self) -> tuple[ErrorReport, ...]:
        """The last ERROR reports the board sent (at most 16), oldest first."""
        return tuple(self._link.error_reports)

    def ping(self, payload: bytes = b"") -> None:
        """A round trip (PING, PONG echoing ``payload``): the board is alive. Any state."""
        self._life.require_open("ping()")
        reply = self._link.request(MessageType.PING, payload)
        if reply.payload != payload:
            raise ProtocolError(f"PONG from {self.port!r} did not echo the PING's payload")

    def read(self, timeout_s: float | None = None) -> SampleT:
        """The next sample, in order, waiting at most ``timeout_s`` (default `read_timeout_s`).

        `DeviceTimeoutError` when none arrives in time; `NotActiveError` when nothing is queued
        and the stream is not running (nothing more will come); `DeviceFaultError` (code 4,
        BROWN_OUT) once the frames from before a board reset are read: the board has dropped its
        stream and configuration, the driver is back to open, and `activate` starts it again.
        """
        bound = (
            self.read_timeout_s
            if timeout_s is None
            else checks.finite_non_negative("timeout_s", timeout_s)
        )
        self._life.require_open("read()")
        link = self._link
        deadline = link.clock.now() + bound
        while True:
            if not link.queued:
                self._check_reset()  # a reset reported while nobody was reading
            active = self._life.is_(LifecycleState.ACTIVE)
            wait = max(0.0, deadline - link.clock.now()) if active else 0.0
            queued = link.next_frame(wait)
            if queued is None:
                self._check_reset()
                if not active:
                    self._life.require_active("reading a stream")
                raise DeviceTimeoutError(
                    f"{self.KIND} on {link.port_name!r}: no stream frame within {bound:.3g} s "
                    f"(streaming at {self._rate_hz} Hz)"
                )
            sample = self._sample(queued)
            if sample is not None:
                return sample

    def read_all(self) -> list[SampleT]:
        """Every sample that has arrived and not been delivered, oldest first (no waiting)."""
        self._life.require_open("read_all()")
        samples = []
        for queued in self._link.drain():
            sample = self._sample(queued)
            if sample is not None:
                samples.append(sample)
        return samples

    # -- internals -----------------------------------------------------------------------------

    def _sample(self, queued: QueuedFrame) -> SampleT | None:
        try:
            sample = self._decode(queued)
        except (ProtocolError, ValueError):
            self._malformed += 1  # counted in stats, never raised from a read
            return None
        self._delivered(sample)
        return sample

    def _check_reset(self) -> None:
        resets = self._link.counts.board_resets
        if resets == self._resets_seen:
            return
        self._resets_seen = resets
        if self._life.is_(LifecycleState.CLOSED):
            return
        self._life.advance(LifecycleState.OPEN)  # the board came back with its defaults
        raise DeviceFaultError(
            f"the {self.KIND} on {self.port!r} reset (brown-out): its stream and configuration "
            "are gone; call activate() again",
            BoardError.BROWN_OUT,
            BoardError.BROWN_OUT.name,
        )

    def _set_config(self, key: int, value: int) -> None:
        self._life.require_open("configuring it")
        self._link.request(MessageType.SET_CONFIG, set_config(key, value))

    def _line_load(self, rate_hz: int) -> float:
        """Share of the line the stream needs (10 bits a byte); warns above 80 % (spec)."""
        per_cycle = self.bytes_per_cycle()
        baud = self._link.baudrate
        load = rate_hz * per_cycle * BITS_PER_BYTE / baud
        if load > LINE_LOAD_WARNING:
            _log.warning(
                "%s on %s: %d Hz x %d bytes needs %.0f %% of %d baud; frames will be lost",
                self.KIND,
                self.port,
                rate_hz,
                per_cycle,
                100 * load,
                baud,
            )
        return load

    def _check_rate(self, rate_hz: object, max_rate_hz: int) -> int:
        """A stream rate in whole hertz (the wire's u16), 1..the board's maximum."""
        return checks.integral_in_range(f"{self.KIND} rate_hz", rate_hz, 1, max_rate_hz)
