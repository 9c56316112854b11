"""The pyserial handler for ``graspio://NAME`` URLs (pyserial imports this module by its name).

``serial.serial_for_url("graspio://NAME", ...)`` finds it once
`graspio.emulators.hosts.inprocess.register_url_scheme` has run. The port is a `SerialBase`, so
pyserial users, pymodbus's sync ``ModbusSerialClient`` and python-can's slcan work unchanged; line
settings (parity, ``rtscts`` ...) are accepted and ignored, except ``timeout``, ``exclusive`` and
the baud rate: a port whose ``baudrate`` is not the endpoint's line rate sends and reads what a
UART at the wrong rate would (`graspio.emulators.hosts.uart_line.resample`), so the device never
sees a valid request; an endpoint with no line rate (USB CDC) ignores it.

Every device call happens on the caller's thread, under the endpoint's lock: ``write`` hands the
bytes to ``device.receive(data, now)`` at once, and ``read``/``in_waiting`` collect what
``device.read_output(now)`` releases. How a read waits depends on the endpoint's clock:

- wall clock (no clock published): ``time.monotonic``; the reader sleeps until the device's next
  event, the deadline, a write from another thread or `cancel_read` (each sleep at most
  `graspio.emulators.hosts.endpoints.MAX_WALL_WAIT_S`);
- a `SteppableClock`: nothing sleeps; the reader calls ``clock.advance_to(min(next event,
  deadline))``, so a read returns exactly at the output's release time, and a read that times out
  has moved time to its deadline. A read that could only end by itself (no timeout, no event)
  raises `SimulatedDeadlockError` instead of hanging. Both waits are the endpoint core's
  (`PublishedEndpoint.wait`), the same as the CAN interface's.

What the port has collected and the client not yet read is bounded, as a tty's receive buffer
is: at most `RX_CAPACITY` bytes (64 KiB, the Linux tty layer's receive buffer limit,
``TTYB_DEFAULT_MEM_LIMIT``, and the pty host's own bound on unread output), or the size of the
read in progress if that is larger. Bytes that arrive past it are dropped, as a UART overrun
loses the incoming bytes, and counted in ``dropped_bytes``. Without the bound, a client that
polls ``in_waiting`` on a streaming device and never reads would grow the port without end.
"""

from __future__ import annotations

import math
from typing import Any

from graspio.emulators.hosts.inprocess import (
    Endpoint,
    EndpointUnpublishedError,
    close_endpoint,
    open_endpoint,
)
from graspio.emulators.hosts.uart_line import FramingError, resample
from serial.serialutil import PortNotOpenError, SerialBase, SerialException, to_bytes

__all__ = ["RX_CAPACITY", "Serial"]

RX_CAPACITY = 65536
"""Bytes a port holds that its client has not read (see the module docstring)."""


class Serial(SerialBase):  # type: ignore[misc]
    """A pyserial port on an in-process endpoint."""

    is_open: bool

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._endpoint: Endpoint | None = None
        self._rx = bytearray()
        self.dropped_bytes = 0
        """Bytes the device sent that found the port's receive buffer full (an overrun)."""
        self._cancel_read = False
        self._holds_exclusive = False
        super().__init__(*args, **kwargs)

    # -- lifecycle ------------------------------------------------------------------------------

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        exclusive = bool(self._exclusive)
        endpoint = open_endpoint(self._port, exclusive=exclusive)
        self._endpoint = endpoint
        self._holds_exclusive = exclusive
        self._rx.clear()
        self._cancel_read = False
        self.is_open = True
        # pyserial's POSIX open flushes the input buffer; so does this one: output released
        # before the open (a reply meant for a previous client) is never read.
        self.reset_input_buffer()

    def close(self) -> None:
        endpoint, self._endpoint = self._endpoint, None
        if self.is_open:
            self.is_open = False
            if endpoint is not None:
                close_endpoint(endpoint, exclusive=self._holds_exclusive)
        self._holds_exclusive = False
        self._rx.clear()

    def _reconfigure_port(self) -> None:
        """Line settings other than the baud rate (read at each transfer) are ignored."""

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    def _update_break_state(self) -> None:
        pass

    # -- data -----------------------------------------------------------------------------------

    def _live(self) -> Endpoint:
        endpoint = self._endpoint
        if not self.is_open or endpoint is None:
            raise PortNotOpenError()
        if not endpoint.published:
            raise EndpointUnpublishedError(f"{self._port!r}: the endpoint was unpublished")
        return endpoint

    def _collect(self, endpoint: Endpoint, now: float, room_for: int = 0) -> None:
        """Take what the device has sent by ``now``, keeping at most `RX_CAPACITY` bytes (or
        ``room_for``, the size of the read in progress, if larger) unread."""
        device = endpoint.device
        device.advance_to(now)
        out = device.read_output(now)
        if out and endpoint.baud is not None:
            # pyserial never sets IGNPAR: a frame with a low stop bit reads as 0x00 (Linux).
            out, _ = resample(
                out,
                sent_baud=endpoint.baud,
                read_baud=int(self._baudrate),
                framing_error=FramingError.NUL,
            )
        if out:
            room = max(RX_CAPACITY, room_for) - len(self._rx)
            if len(out) > room:
                self.dropped_bytes += len(out) - max(room, 0)
                out = out[: max(room, 0)]
            self._rx += out

    def write(self, data: bytes | bytearray | memoryview) -> int:
        payload = bytes(to_bytes(data))
        endpoint = self._live()
        line = payload
        if endpoint.baud is not None:
            line, _ = resample(payload, sent_baud=int(self._baudrate), read_baud=endpoint.baud)
        with endpoint.cond:
            now = endpoint.now()
            endpoint.device.advance_to(now)
            if line:
                endpoint.device.receive(line, now)
            endpoint.cond.notify_all()  # a reader on another thread may have output due now
        return len(payload)

    def read(self, size: int = 1) -> bytes:
        endpoint = self._live()
        if size <= 0:
            return b""
        with endpoint.cond:
            now = endpoint.now()
            timeout = self._timeout
            deadline = math.inf if timeout is None else now + timeout
            while True:
                self._collect(endpoint, now, size)
                if len(self._rx) >= size or now >= deadline:
                    break
                if self._cancel_read:
                    self._cancel_read = False
                    break
                endpoint.wait(now, deadline, repr(self._port))
                self._live()
                now = endpoint.now()
            data = bytes(self._rx[:size])
            del self._rx[:size]
        return data

    @property
    def in_waiting(self) -> int:
        """Bytes ready to read. On simulated time each poll also lets up to the endpoint's
        ``poll_step_s`` pass toward the device's next event (a polling client sleeps between
        polls; pymodbus's sync client waits for a reply this way)."""
        endpoint = self._live()
        with endpoint.cond:
            now = endpoint.now()
            self._collect(endpoint, now)
            clock = endpoint.clock
            if clock is not None and endpoint.poll_step_s > 0:
                event = endpoint.device.next_event_s()
                if event is not None and event > now:
                    clock.advance_to(min(event, now + endpoint.poll_step_s))
                    self._collect(endpoint, clock.now())
            return len(self._rx)

    @property
    def out_waiting(self) -> int:
        self._live()
        return 0  # writes reach the device at once

    def reset_input_buffer(self) -> None:
        endpoint = self._live()
        with endpoint.cond:
            self._collect(endpoint, endpoint.now())
            self._rx.clear()

    def reset_output_buffer(self) -> None:
        self._live()

    def flush(self) -> None:
        if not self.is_open:
            raise PortNotOpenError()

    def cancel_read(self) -> None:
        """End a read in progress (or the next one) early; it returns what it has."""
        endpoint = self._endpoint
        self._cancel_read = True
        if endpoint is not None:
            with endpoint.cond:
                endpoint.cond.notify_all()

    def cancel_write(self) -> None:
        pass  # writes never block

    # -- modem lines: a null-modem that is always ready ------------------------------------------

    @property
    def cts(self) -> bool:
        self._live()
        return True

    @property
    def dsr(self) -> bool:
        self._live()
        return True

    @property
    def ri(self) -> bool:
        self._live()
        return False

    @property
    def cd(self) -> bool:
        self._live()
        return True
