"""The REMODEL finger boards of paper 002 on their 1 Mbaud serial lines.

`RemodelTactileFinger` (5 x 5 taxels) and `RemodelProximityFinger` (up to four VL6180X) speak
the boards' own protocol (specs/README.md, REMODEL; `graspio.protocols.remodel`): one letter out,
a reply of known length back, no framing. ``open`` identifies the board with ``b`` and ``c`` and
refuses the wrong one (`WrongBoardError`); each ``poll`` then sends ``a``.

Keeping in step without framing: every exchange flushes the input first and reads exactly the
reply's length within ``reply_timeout_s`` on the injected clock. No byte within the bound is a
`DeviceTimeoutError`; some but not all, or more than the reply right behind it, a `FrameError`.
After either, the next exchange first waits for the line to go quiet for one
``reply_timeout_s`` (at most three in all), discarding whatever arrives, then flushes: a reply
that comes late, up to two bounds after its poll, is never read as the answer to a later one,
and the cost is up to one extra bound on the poll after a failure. (A reply later still can be:
without framing nothing tells it from the next one, and the published host has no defence at
all.) Reading moves no hardware: ``poll`` (alias ``update``) works from ``open`` on.
"""

from __future__ import annotations

from typing import Generic, Self, TypeVar

import numpy as np
import serial
from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import (
    DeviceFaultError,
    DeviceTimeoutError,
    FrameError,
    PortNotOpenError,
    ProtocolError,
)
from graspio.drivers.interfaces import (
    Clock,
    LifecycleState,
    RemodelProximitySample,
    RemodelRange,
    RemodelRangeStatus,
    RemodelTactileSample,
)
from graspio.drivers.lifecycle import LifecycleMachine
from graspio.drivers.serial_link import open_serial, read_until_deadline, serial_errors
from graspio.protocols.errors import UnknownMessageError
from graspio.protocols.remodel import (
    BAUD,
    ID_LENGTH,
    MAX_PROXIMITY_SENSORS,
    POLL_COUNT,
    POLL_DATA,
    POLL_ID,
    TACTILE_REPLY_LENGTH,
    TACTILE_TAXELS,
    BoardId,
    BoardKind,
    ProximityCode,
    decode_board_id,
    decode_count,
    decode_proximity_reply,
    decode_tactile_reply,
)

__all__ = ["RemodelProximityFinger", "RemodelTactileFinger", "WrongBoardError"]

SampleT = TypeVar("SampleT", RemodelTactileSample, RemodelProximitySample)

_EPS_S = 1e-9
"""Time left below this counts as none: a port timeout that small cannot move a clock that
reads e.g. 100.05 s (float resolution), and a loop on it would spin."""

_STATUS = {
    ProximityCode.EARLY_CONVERGENCE_ESTIMATE: RemodelRangeStatus.STATUS_6,
    ProximityCode.MAX_CONVERGENCE: RemodelRangeStatus.NO_TARGET,
    ProximityCode.OTHER_ERROR: RemodelRangeStatus.ERROR,
}


MAX_BAUD = 12_000_000


class WrongBoardError(ProtocolError):
    """The port answers, but not as the expected REMODEL board: ``board_id`` is what ``b``
    returned (None when the answer was not an id at all)."""

    def __init__(self, message: str, board_id: str | None = None) -> None:
        super().__init__(message)
        self.board_id = board_id


class _PollLink:
    """One board on one serial line: flush, one letter, a bounded read of a fixed length."""

    def __init__(self, port: str, clock: Clock, baudrate: int, reply_timeout_s: float) -> None:
        self.port_name = port
        self.clock = clock
        self.baudrate = checks.integral_in_range("baudrate", baudrate, 1, MAX_BAUD)
        self.reply_timeout_s = checks.timeout_s("reply_timeout_s", reply_timeout_s)
        self._serial: serial.SerialBase | None = None
        self._out_of_step = False
        self.timeouts = 0
        self.frame_errors = 0
        self.discarded_bytes = 0

    def open(self) -> None:
        if self._serial is None:
            self._serial = open_serial(
                self.port_name, baudrate=self.baudrate, timeout_s=self.reply_timeout_s
            )
            self._out_of_step = False

    def close(self) -> None:
        port, self._serial = self._serial, None
        if port is not None:
            with serial_errors(self.port_name):
                port.close()

    def exchange(self, letter: bytes, length: int, timeout_s: float) -> tuple[bytes, float]:
        """Send ``letter``; return exactly ``length`` reply bytes and when the letter went out."""
        port = self._serial
        if port is None:
            raise PortNotOpenError(f"{self.port_name!r} is not open")
        with serial_errors(self.port_name):
            if self._out_of_step:
                self._wait_for_quiet(port)
            port.reset_input_buffer()
            port.write(letter)
            sent_s = self.clock.now()
            data = self._read(port, length, sent_s + timeout_s, timeout_s)
            extra = port.in_waiting if len(data) == length else 0
        what = f"{self.port_name!r}: the reply to {letter.decode('ascii')!r}"
        if not data:
            self.timeouts += 1
            self._out_of_step = True
            raise DeviceTimeoutError(f"{what} did not come within {timeout_s:.3g} s")
        if len(data) < length or extra:
            self.frame_errors += 1
            self._out_of_step = True
            got = f"{len(data)}" if extra == 0 else f"{length} and {extra} more at once"
            raise FrameError(f"{what} is {length} bytes, got {got} within {timeout_s:.3g} s")
        self._out_of_step = False
        return data, sent_s

    def _read(
        self, port: serial.SerialBase, length: int, deadline: float, timeout_s: float
    ) -> bytes:
        return read_until_deadline(port, length, deadline, self.clock, timeout_s)

    def _wait_for_quiet(self, port: serial.SerialBase) -> None:
        """Discard input until the line is quiet for a bound (a noisy line: three at most)."""
        quiet_s = self.reply_timeout_s
        start = last = self.clock.now()
        while True:
            now = self.clock.now()
            remaining = min(quiet_s - (now - last), 3 * quiet_s - (now - start))
            if remaining < _EPS_S:
                break
            port.timeout = remaining
            chunk = port.read(4096)
            if chunk:
                self.discarded_bytes += len(chunk)
                last = self.clock.now()
        self._out_of_step = False


class _RemodelFinger(Generic[SampleT]):
    """Lifecycle, identification and the last sample, shared by both boards."""

    _kind: BoardKind

    def __init__(self, link: _PollLink, open_timeout_s: float) -> None:
        self.port = link.port_name
        self.reply_timeout_s = link.reply_timeout_s
        self.open_timeout_s = checks.timeout_s("open_timeout_s", open_timeout_s)
        self._link = link
        self._life = LifecycleMachine(f"the REMODEL finger on {self.port!r}")
        self._board: BoardId | None = None
        self._count = 0
        self._last: SampleT | None = None

    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    @property
    def sample(self) -> SampleT | None:
        """The last sample read (no I/O)."""
        return self._last

    @property
    def lifecycle_state(self) -> LifecycleState:
        return self._life.state

    @property
    def board_id(self) -> str | None:
        """The board's answer to ``b`` (``F001``, ``P001``), once open."""
        return self._board.text if self._board else None

    @property
    def timeouts(self) -> int:
        return self._link.timeouts

    @property
    def frame_errors(self) -> int:
        return self._link.frame_errors

    def open(self) -> None:
        """Open the port and identify the board (``b``, then ``c``); nothing else is sent."""
        if not self._life.is_(LifecycleState.CLOSED):
            return
        self._link.open()
        try:
            self._board = self._identify()
            self._count = self._element_count()
        except BaseException:
            self._link.close()
            raise
        self._life.advance(LifecycleState.OPEN)

    def configure(self) -> None:
        self._life.require_open("configure()")
        if self._life.is_(LifecycleState.OPEN):
            self._life.advance(LifecycleState.CONFIGURED)

    def activate(self) -> None:
        self._life.require_open("activate()")
        self.configure()
        self._life.advance(LifecycleState.ACTIVE)

    def deactivate(self) -> None:
        if self._life.is_(LifecycleState.ACTIVE):
            self._life.advance(LifecycleState.CONFIGURED)

    def close(self) -> None:
        """Close the port (the board keeps no state to undo). Safe to call twice."""
        self._life.advance(LifecycleState.CLOSED)
        self._link.close()

    def _identify(self) -> BoardId:
        try:
            data, _ = self._link.exchange(POLL_ID, ID_LENGTH, self.open_timeout_s)
            board = decode_board_id(data)
        except (FrameError, UnknownMessageError) as exc:
            raise WrongBoardError(
                f"{self.port!r} did not answer 'b' with a REMODEL board id ({exc}); the"
                " published tactile firmware answers every byte with data and has no id",
            ) from exc
        if board.kind is not self._kind:
            raise WrongBoardError(
                f"{self.port!r} is a {board.kind.name.lower()} board ({board.text!r}), not a"
                f" {self._kind.name.lower()} one",
                board.text,
            )
        return board

    def _element_count(self) -> int:
        try:
            data, _ = self._link.exchange(POLL_COUNT, 1, self.open_timeout_s)
        except FrameError as exc:
            raise WrongBoardError(
                f"{self.port!r}: bad answer to 'c': {exc}", self.board_id
            ) from exc
        return decode_count(data)

    def _poll_bytes(self, length: int) -> tuple[bytes, float]:
        self._life.require_open("poll()")
        return self._link.exchange(POLL_DATA, length, self.reply_timeout_s)


class RemodelTactileFinger(_RemodelFinger[RemodelTactileSample]):
    """The REMODEL 5 x 5 tactile finger (``F001``): ``poll()`` -> `RemodelTactileSample`.

    ``reply_timeout_s`` bounds each poll: a frame takes about 1 ms on the line, the rest is
    the USB adapter's latency (the published host runs ``setserial low_latency`` for 500 Hz).
    ``open_timeout_s`` bounds the identification at open.
    """

    _kind = BoardKind.TACTILE

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None = None,
        baudrate: int = BAUD,
        reply_timeout_s: float = 0.05,
        open_timeout_s: float = 1.0,
    ) -> None:
        link = _PollLink(port, clock or REAL_CLOCK, baudrate, reply_timeout_s)
        super().__init__(link, open_timeout_s)

    def _element_count(self) -> int:
        count = super()._element_count()
        if count != TACTILE_TAXELS:
            raise WrongBoardError(
                f"{self.port!r} reports {count} taxels; this driver reads the 5 x 5 finger",
                self.board_id,
            )
        return count

    def poll(self) -> RemodelTactileSample:
        """Send ``a`` and decode the 50-byte reply."""
        data, sent_s = self._poll_bytes(TACTILE_REPLY_LENGTH)
        taxels = np.array(decode_tactile_reply(data), dtype=np.uint16)
        taxels.flags.writeable = False
        self._last = RemodelTactileSample(taxels, sent_s)
        return self._last

    update = poll


class RemodelProximityFinger(_RemodelFinger[RemodelProximitySample]):
    """The REMODEL proximity finger (``P001``, up to four VL6180X): ``poll()`` ->
    `RemodelProximitySample`.

    ``reply_timeout_s`` bounds each poll: the board ranges all its sensors before it answers,
    about 13 ms for one sensor and 25 ms for four on a near target, 75 ms when nothing is in
    range (every sensor then runs to its max convergence time).
    ``expected_sensors``, if given, makes ``open`` refuse a board that found another number
    (a `DeviceFaultError` named ``SENSORS_MISSING``): the firmware skips a sensor that does not
    answer at bring-up. A board that found none is refused the same way.
    """

    _kind = BoardKind.PROXIMITY

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None = None,
        baudrate: int = BAUD,
        reply_timeout_s: float = 0.2,
        open_timeout_s: float = 1.0,
        expected_sensors: int | None = None,
    ) -> None:
        if expected_sensors is not None:
            top = MAX_PROXIMITY_SENSORS
            checks.integral_in_range("expected_sensors", expected_sensors, 1, top)
        link = _PollLink(port, clock or REAL_CLOCK, baudrate, reply_timeout_s)
        super().__init__(link, open_timeout_s)
        self.expected_sensors = expected_sensors

    @property
    def sensor_count(self) -> int:
        """The sensors the board found at bring-up (its answer to ``c``); 0 before open."""
        return self._count

    def _element_count(self) -> int:
        count = super()._element_count()
        if count > MAX_PROXIMITY_SENSORS:
            raise WrongBoardError(
                f"{self.port!r} reports {count} sensors; the board has four chip enables",
                self.board_id,
            )
        expected = self.expected_sensors
        if count == 0 or (expected is not None and count != expected):
            wanted = f", {expected} expected" if expected is not None else ""
            raise DeviceFaultError(
                f"{self.port!r}: the board found {count} VL6180X{wanted}", count, "SENSORS_MISSING"
            )
        return count

    def poll(self) -> RemodelProximitySample:
        """Send ``a`` and decode one byte per sensor."""
        data, sent_s = self._poll_bytes(self._count)
        ranges = []
        for raw, value in zip(data, decode_proximity_reply(data, self._count), strict=True):
            if isinstance(value, ProximityCode):
                ranges.append(RemodelRange(None, _STATUS[value], raw))
            else:
                ranges.append(RemodelRange(value, RemodelRangeStatus.OK, raw))
        self._last = RemodelProximitySample(tuple(ranges), sent_s)
        return self._last

    update = poll
