"""A Lawicel SLCAN USB-CAN adapter in front of an emulated CAN bus, as a `ByteDevice`.

``PtyHost(SlcanDevice(bus))`` is what python-can's slcan interface opens
(``can.Bus(interface="slcan", channel=<pty path>, bitrate=1000000)``); the in-process
``graspio://`` serial URL serves it too. The adapter behaves as a CAN232/CANUSB does
(`graspio.protocols.slcan` cites the command list):

- it powers up closed and without a bit rate: ``S0``..``S8`` or ``sxxyy`` first, then ``O`` (or
  ``L``, listen only); setup commands (``S s Z M m X``) are accepted only while closed; every
  command is answered CR (OK) or BEL (error), a transmit ``z``/``Z`` CR, ``V``/``v``/``N``/``F``
  with their value;
- frames the host sends while open go to ``can.receive(frame, now)``; frames the bus carries
  come out as SLCAN lines at the time they fall due (the host sleeps on `next_event_s`, which is
  the bus's), with a millisecond timestamp since the channel opened when ``Z1`` is set;
- ``X0`` keeps received frames in a FIFO of ``fifo_frames`` until ``P``/``A`` polls them; a full
  FIFO drops the newest and raises the data-overrun flag that ``F`` reports (and clears);
- ``bus_bitrate``: the rate the emulated bus runs at. Opened at another rate (more than 1 % off),
  the adapter sees only bus errors: nothing passes either way, and ``F`` reports BUS_ERROR, as on
  a real bus where nobody would acknowledge; None accepts any rate;
- acceptance code and mask (``M``/``m``) are stored but do not filter: every frame passes, as with
  the power-up mask 0xFFFFFFFF (SJA1000 dual-filter semantics are not emulated);
- what the adapter sends and the host has not collected is bounded, as its USB transmit buffer
  is: at most ``output_capacity`` bytes (`OUTPUT_CAPACITY`, 4096), past which a line is dropped
  whole and counted in ``dropped_output_bytes``; a dropped bus frame also counts in
  ``dropped_frames`` and raises DATA_OVERRUN, as the adapter's overflowing FIFO does. In auto-poll
  mode (``X1``, the default) every bus frame is pushed at once, so a host that serves the bus
  but does not collect (an in-process port written to and never read) would otherwise grow it
  without end. Input needs no bound of its own: the command decoder holds at most one line
  (``max_line``) and answers each command as it ends.

While closed, the bus keeps running (its nodes broadcast on their own) and its frames are drained
and discarded, as an adapter in reset mode ignores the bus.
"""

from __future__ import annotations

from collections import deque

from graspio.emulators.can_device import CanDevice
from graspio.protocols.can_frame import CanFrame
from graspio.protocols.slcan import (
    ERROR,
    MAX_LINE,
    OK,
    POLL_ALL_END,
    TIMESTAMP_WRAP_MS,
    Command,
    Invalid,
    Open,
    Plain,
    SetAcceptanceCode,
    SetAcceptanceMask,
    SetAutoPoll,
    SetBitrate,
    SetBitTiming,
    SetTimestamps,
    SlcanCommandDecoder,
    StatusFlag,
    Transmit,
    Unknown,
    encode_frame,
    encode_serial_number,
    encode_status,
    encode_transmit_ack,
    encode_version,
)

__all__ = ["DEFAULT_BUS_BITRATE", "OUTPUT_CAPACITY", "SlcanDevice"]

DEFAULT_BUS_BITRATE = 1_000_000
"""The Barrett hand's bus (barrett-can.md §9.1)."""

OUTPUT_CAPACITY = 4096
"""Bytes the adapter keeps for a host that has not collected them: the transmit bound of every
serial emulator (`graspio.emulators.device.DEFAULT_OUTPUT_CAPACITY`), some 130 of the longest
lines (an extended 8-byte frame with a timestamp is 31 bytes), four times the 32-frame FIFO."""

_BITRATE_TOLERANCE = 0.01
_SETUP = (
    SetBitrate,
    SetBitTiming,
    SetTimestamps,
    SetAcceptanceCode,
    SetAcceptanceMask,
    SetAutoPoll,
)


class SlcanDevice:
    """The adapter. ``version`` is the ``V`` reply (4 characters; python-can reads two decimal
    numbers, hardware then software), also used for ``v``; ``serial`` the ``N`` reply."""

    def __init__(
        self,
        can: CanDevice,
        *,
        version: str = "1013",
        serial: str = "GRSP",
        bus_bitrate: int | None = DEFAULT_BUS_BITRATE,
        fifo_frames: int = 32,
        max_line: int = MAX_LINE,
        output_capacity: int = OUTPUT_CAPACITY,
    ) -> None:
        if fifo_frames <= 0:
            raise ValueError(f"fifo_frames {fifo_frames} must be positive")
        if output_capacity < 1:
            raise ValueError(f"output_capacity {output_capacity} must be at least one byte")
        self._version_reply = encode_version(version)
        self._firmware_reply = encode_version(version, firmware_only=True)
        self._serial_reply = encode_serial_number(serial)
        self.can = can
        self.bus_bitrate = bus_bitrate
        self._decoder = SlcanCommandDecoder(max_line)
        self._out = bytearray()
        self.output_capacity = output_capacity
        self.dropped_output_bytes = 0
        """Bytes of replies and bus lines dropped because the host had not collected enough."""
        self._fifo: deque[bytes] = deque()
        self._fifo_frames = fifo_frames
        self.bitrate: float | None = None
        """The configured CAN bit rate (bit/s), None until ``S``/``s``."""
        self.is_open = False
        self.listen_only = False
        self.timestamps = False
        self.auto_poll = True
        self.acceptance_code = 0x00000000
        self.acceptance_mask = 0xFFFFFFFF
        self.flags = StatusFlag(0)
        self._opened_at_s = 0.0
        self.frames_to_bus = 0
        self.frames_from_bus = 0
        self.dropped_frames = 0
        """Bus frames lost to a full FIFO or transmit buffer, or to a bit-rate mismatch."""

    # -- ByteDevice -----------------------------------------------------------------------------

    def advance_to(self, now_s: float) -> None:
        self.can.advance_to(now_s)
        self._pull(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        self.can.advance_to(now_s)
        self._pull(now_s)  # frames already on the wire come out before the answers
        for command in self._decoder.feed(data):
            self._send(self._execute(command, now_s))

    def read_output(self, now_s: float) -> bytes:
        self.can.advance_to(now_s)
        self._pull(now_s)
        out = bytes(self._out)
        self._out.clear()
        return out

    def next_event_s(self) -> float | None:
        return self.can.next_event_s()

    @property
    def line_baud(self) -> None:
        """None: a USB CDC device, which ignores the baud rate a client sets."""
        return None

    # -- state ----------------------------------------------------------------------------------

    @property
    def held_output_bytes(self) -> int:
        """Bytes sent and not yet collected by the host (at most ``output_capacity``)."""
        return len(self._out)

    def _send(self, line: bytes) -> bool:
        """Queue ``line`` for the host whole, or drop and count it if it does not fit."""
        if len(self._out) + len(line) > self.output_capacity:
            self.dropped_output_bytes += len(line)
            return False
        self._out += line
        return True

    @property
    def dropped_lines(self) -> int:
        """Command lines over the line cap (answered BEL)."""
        return self._decoder.dropped_lines

    @property
    def on_bus(self) -> bool:
        """Open at the bus's bit rate: frames pass."""
        if not self.is_open or self.bitrate is None:
            return False
        if self.bus_bitrate is None:
            return True
        return abs(self.bitrate - self.bus_bitrate) <= _BITRATE_TOLERANCE * self.bus_bitrate

    def _pull(self, now_s: float) -> None:
        frames = self.can.read_output(now_s)
        if not frames or not self.is_open:
            return  # reset mode: the controller takes no part in the bus
        if not self.on_bus:
            self.flags |= StatusFlag.BUS_ERROR
            self.dropped_frames += len(frames)
            return
        for frame in frames:
            self.frames_from_bus += 1
            line = encode_frame(frame, self._timestamp_ms(now_s) if self.timestamps else None)
            if self.auto_poll:
                if not self._send(line):
                    self.flags |= StatusFlag.DATA_OVERRUN
                    self.dropped_frames += 1
            elif len(self._fifo) < self._fifo_frames:
                self._fifo.append(line)
            else:
                self.flags |= StatusFlag.DATA_OVERRUN
                self.dropped_frames += 1

    def _timestamp_ms(self, now_s: float) -> int:
        return int((now_s - self._opened_at_s) * 1000) % TIMESTAMP_WRAP_MS

    # -- commands -------------------------------------------------------------------------------

    def _execute(self, command: Command, now_s: float) -> bytes:
        if isinstance(command, (Unknown, Invalid)):
            return ERROR
        if isinstance(command, _SETUP):
            return self._setup(command) if not self.is_open else ERROR
        if isinstance(command, Open):
            return self._open(command, now_s)
        if isinstance(command, Transmit):
            return self._transmit(command.frame, now_s) if self.is_open else ERROR
        return self._plain(command)

    def _plain(self, command: Plain) -> bytes:
        match command:
            case Plain.EMPTY:
                return OK
            case Plain.VERSION:
                return self._version_reply
            case Plain.FIRMWARE_VERSION:
                return self._firmware_reply
            case Plain.SERIAL_NUMBER:
                return self._serial_reply
        if not self.is_open:
            return ERROR  # C, F, P and A are only active while open
        match command:
            case Plain.CLOSE:
                self.is_open = False
                self.listen_only = False
                self._fifo.clear()
                return OK
            case Plain.STATUS:
                flags, self.flags = self.flags, StatusFlag(0)
                return encode_status(int(flags))
            case Plain.POLL if not self.auto_poll:
                return self._fifo.popleft() if self._fifo else OK
            case Plain.POLL_ALL if not self.auto_poll:
                out = b"".join(self._fifo)
                self._fifo.clear()
                return out + POLL_ALL_END
        return ERROR  # P and A while auto-poll is on

    def _setup(self, command: Command) -> bytes:
        match command:
            case SetBitrate(bitrate=bitrate) | SetBitTiming(bitrate=bitrate):
                self.bitrate = bitrate
            case SetTimestamps(enabled=enabled):
                self.timestamps = enabled
            case SetAutoPoll(enabled=enabled):
                self.auto_poll = enabled
            case SetAcceptanceCode(value=value):
                self.acceptance_code = value
            case SetAcceptanceMask(value=value):
                self.acceptance_mask = value
        return OK

    def _open(self, command: Open, now_s: float) -> bytes:
        if self.is_open or self.bitrate is None:
            return ERROR  # already open, or never set up with S/s
        self.is_open = True
        self.listen_only = command.listen_only
        self.flags = StatusFlag(0)
        self._opened_at_s = now_s
        return OK

    def _transmit(self, frame: CanFrame, now_s: float) -> bytes:
        if self.listen_only:
            return ERROR
        if self.on_bus:
            self.can.receive(frame, now_s)
            self.frames_to_bus += 1
        else:
            # Queued by the adapter, but nobody on a bus at another rate acknowledges it.
            self.flags |= StatusFlag.BUS_ERROR
        return encode_transmit_ack(frame.is_extended_id)
