"""A Bus Pirate v3/v4 (legacy firmware) in binary I2C mode as an `I2CBus` (reference §2.4).

Opening enters the mode with a bounded handshake: 20 0x00 bytes (the user terminal needs 20; in
BBIO or I2C mode the first one already answers), read until ``BBIO1``, let the extra answers
drain, 0x02 -> ``I2C1``, then the peripherals (power, pull-ups, AUX and CS high) and the speed,
each answering 0x01. AUX and CS are the chip-enable pins; they start high (the sensors enabled,
as the boards' pull-ups hold them when the pins float).

Transfers, each one round trip (the commands of a transfer are sent together):

- ``write``: 0x02 START, bulk writes of the address byte and the data (0x1n, 16 bytes each, one
  ACK bit per byte), 0x03 STOP. The ACK bits say which byte was refused.
- ``read``: one 0x08 write-then-read carrying only the address byte.
- ``write_read``: the Bus Pirate has no repeated start in 0x08, so it is two transactions with a
  STOP between: the write as above, then the read as 0x08 (reference §2.4; the VL6180X serves
  both styles).

A NACK in 0x08 answers 0x00 and leaves the bus taken, so the driver sends STOP before raising
`I2CNackError`. A transfer that does not complete within ``response_timeout_s`` plus its line
and bus time raises `DeviceTimeoutError`, and the next call enters the mode again first; a lost
port raises `DisconnectedError`. ``close`` sends 0x00 (to BBIO) and 0x0F: the Bus Pirate resets
to its user terminal with its power supply and pins off, as after power-up.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import serial
from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import (
    CommandRangeError,
    DeviceTimeoutError,
    GraspioError,
    I2CNackError,
    ProtocolError,
)
from graspio.drivers.interfaces import Clock
from graspio.drivers.serial_bridge import SerialBridge
from graspio.drivers.serial_link import (
    open_serial,
    read_until_deadline,
    serial_errors,
)
from graspio.protocols import buspirate as bp

PINS = ("AUX", "CS")
ENTRY_ROUNDS = 2  # batches of 20 0x00 before giving up
DRAIN_QUIET_S = 0.02  # no byte for this long: the handshake's extra answers are all in
RESPONSE_TIMEOUT_S = 0.2
T = TypeVar("T")


def _write_request(address: int, data: bytes) -> bytes:
    """START, the address byte and ``data`` as bulk writes of up to 16 bytes, STOP."""
    wire = bytes((bp.address_byte(address, False),)) + data
    out = bytearray((bp.START,))
    for i in range(0, len(wire), bp.MAX_BULK_BYTES):
        out += bp.bulk_write(wire[i : i + bp.MAX_BULK_BYTES])
    return bytes(out + bytes((bp.STOP,)))


def _read_request(address: int, count: int) -> bytes:
    """0x08 carrying only the address byte (R), reading ``count`` bytes."""
    return bp.write_then_read(bytes((bp.address_byte(address, True),)), count)


class BusPirateI2C(SerialBridge):
    """``BusPirateI2C("/dev/ttyUSB0")``: open, enter binary I2C mode, serve `I2CBus` calls."""

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None = None,
        baudrate: int = bp.DEFAULT_BAUD,
        speed_khz: int = 100,
        power: bool = True,
        pullups: bool = True,
        response_timeout_s: float = RESPONSE_TIMEOUT_S,
    ) -> None:
        speed_khz = checks.integral_in_range("speed_khz", speed_khz, 1, 400)
        response_timeout_s = checks.timeout_s("response_timeout_s", response_timeout_s)
        checks.integral_in_range("baudrate", baudrate, 1, 12_000_000)
        self._speed_command = bp.speed_command(speed_khz)  # CommandRangeError before any I/O
        super().__init__(port)
        self.speed_khz = speed_khz
        self.baudrate = baudrate
        self.response_timeout_s = response_timeout_s
        self._clock: Clock = clock or REAL_CLOCK
        self._peripherals = bp.Peripherals(power=power, pullups=pullups, aux=True, cs=True)

    # -- I2CBus --------------------------------------------------------------------------------
    @property
    def chip_enable_pins(self) -> tuple[str, ...]:
        return PINS

    def set_chip_enable(self, pin: str, high: bool) -> None:
        if pin not in PINS:
            raise CommandRangeError(f"the Bus Pirate's chip-enable pins are {PINS}, not {pin!r}")
        with self._lock:
            wanted = bp.Peripherals(
                self._peripherals.power,
                self._peripherals.pullups,
                high if pin == "AUX" else self._peripherals.aux,
                high if pin == "CS" else self._peripherals.cs,
            )
            self._transfer(lambda: self._command(bytes((wanted.encode(),)), b"\x01", "0x4x"))
            self._peripherals = wanted

    def write(self, address: int, data: bytes) -> None:
        address = checks.i2c_bus_address(address)
        request = _write_request(address, bytes(data))

        def run() -> None:
            self._raise_nack(address, self._write_reply(request, len(data)))

        with self._lock:
            self._transfer(run)

    def read(self, address: int, count: int) -> bytes:
        address, count = (
            checks.i2c_bus_address(address),
            checks.byte_count(count, bp.MAX_WRITE_THEN_READ),
        )
        request = _read_request(address, count)

        def run() -> bytes:
            data = self._read_reply(request, count)
            if data is None:
                self._raise_nack(address, 0)
            return data or b""

        with self._lock:
            return self._transfer(run)

    def write_read(self, address: int, data: bytes, count: int) -> bytes:
        address, count = (
            checks.i2c_bus_address(address),
            checks.byte_count(count, bp.MAX_WRITE_THEN_READ),
        )
        write, read = _write_request(address, bytes(data)), _read_request(address, count)

        def run() -> bytes:
            refused = self._write_reply(write + read, len(data), extra=len(read) + count)
            # The read was sent with the write, so it ran whatever the write's fate.
            result = self._read_reply(b"", count)
            self._raise_nack(address, refused)
            if result is None:
                self._raise_nack(address, 0)
            return result or b""

        with self._lock:
            return self._transfer(run)

    def _open_port(self) -> serial.SerialBase:
        return open_serial(self.port_name, baudrate=self.baudrate, timeout_s=0)

    def close(self) -> None:
        """Back to the user terminal (0x00, 0x0F), then close the port. Safe to call twice."""
        with self._lock:
            self._closed = True  # a transfer after this does not reopen
            port = self._port
            if port is None:
                return
            try:
                with serial_errors(self.port_name):
                    port.reset_input_buffer()
                    port.write(bytes((bp.EXIT_TO_BBIO, bp.BBIO_HARDWARE_RESET)))
                    port.flush()
            except GraspioError:
                pass  # the bridge is gone: nothing left to tidy
            self._close_port()

    # -- the handshake -------------------------------------------------------------------------
    def _enter(self) -> None:
        port = self._live()
        with serial_errors(self.port_name):
            port.reset_input_buffer()
            seen = bytearray()
            for _ in range(ENTRY_ROUNDS):
                port.write(bytes(bp.ENTRY_ZEROS))
                bound = self._bound(bp.ENTRY_ZEROS * (1 + len(bp.BBIO_VERSION)), 0)
                if self._read_until(seen, bp.BBIO_VERSION, bound):
                    break
            else:
                raise DeviceTimeoutError(
                    f"{self.port_name!r}: no {bp.BBIO_VERSION!r} after"
                    f" {ENTRY_ROUNDS * bp.ENTRY_ZEROS} 0x00 bytes: no Bus Pirate (legacy"
                    f" firmware) answers there (last bytes {bytes(seen[-32:])!r})"
                )
            self._drain()
        self._command(bytes((bp.BBIO_ENTER_I2C,)), bp.I2C_VERSION, "0x02 (enter I2C)")
        setup = bytes((self._peripherals.encode(), self._speed_command))
        self._command(setup, b"\x01\x01", "peripherals and speed")
        self._synced = True

    def _read_until(self, seen: bytearray, marker: bytes, bound_s: float) -> bool:
        port = self._live()
        deadline = self._clock.now() + bound_s
        while marker not in seen:
            more = self._read_exact(port, len(marker), deadline)
            if not more:
                return False
            seen += more
        return True

    def _drain(self) -> None:
        """Read until the line has been quiet for `DRAIN_QUIET_S` (bounded: 4096 bytes)."""
        port = self._live()
        port.timeout = DRAIN_QUIET_S
        for _ in range(4096 // 64):
            if not port.read(64):
                return

    # -- transfers -----------------------------------------------------------------------------
    def _transfer(self, run: Callable[[], T]) -> T:
        self._ensure_open()
        if not self._synced:
            self._enter()
        try:
            return run()
        except I2CNackError:
            raise
        except (DeviceTimeoutError, ProtocolError):
            self._synced = False  # the bridge may be mid-command: enter the mode again first
            raise

    def _write_reply(self, request: bytes, data_len: int, extra: int = 0) -> int | None:
        """Send ``request`` (from `_write_request`, maybe more after it) and check the write's
        answer: 0x01, per bulk write 0x01 and its ACK bits, 0x01. Returns the index of the first
        refused byte (0 = the address), or None."""
        wire_len = 1 + data_len
        sizes = [
            min(bp.MAX_BULK_BYTES, wire_len - i) for i in range(0, wire_len, bp.MAX_BULK_BYTES)
        ]
        reply = self._exchange(request, 2 + len(sizes) + wire_len, extra=extra)
        acks = bytearray()
        pos = 1
        for size in sizes:
            if reply[pos] != bp.OK:
                break
            acks += reply[pos + 1 : pos + 1 + size]
            pos += 1 + size
        if reply[0] != bp.OK or reply[-1] != bp.OK or len(acks) != wire_len or max(acks) > 1:
            raise ProtocolError(f"unexpected answer to START, bulk write, STOP: {reply.hex(' ')}")
        return acks.index(bp.BIT_NACK) if bp.BIT_NACK in acks else None

    def _read_reply(self, request: bytes, count: int) -> bytes | None:
        """Send a 0x08 (or nothing, if it went with an earlier request) and take its answer:
        the data, or None after a NACK (the bus is then freed with STOP)."""
        first = self._exchange(request, 1, flush=bool(request), extra=count)
        if first[0] == bp.OK:
            return self._exchange(b"", count, flush=False)
        if first[0] != bp.FAILED:
            raise ProtocolError(f"0x08 answered {first[0]:#04x}")
        self._command(bytes((bp.STOP,)), b"\x01", "STOP after a NACK")  # 0x08 left the bus taken
        return None

    @staticmethod
    def _raise_nack(address: int, index: int | None) -> None:
        if index is None:
            return
        what = "its address" if index == 0 else f"data byte {index}"
        raise I2CNackError(f"I2C 0x{address:02X} did not acknowledge {what}", address, index)

    def _command(self, request: bytes, expected: bytes, what: str) -> None:
        reply = self._exchange(request, len(expected))
        if reply != expected:
            raise ProtocolError(f"{what}: expected {expected!r}, got {reply!r}")

    def _bound(self, byte_count: int, i2c_bytes: int) -> float:
        """The response timeout plus the line time of ``byte_count`` and the bus time of
        ``i2c_bytes`` (9 clocks each)."""
        line = byte_count * 10 / self.baudrate
        return self.response_timeout_s + line + i2c_bytes * 9 / (self.speed_khz * 1e3)

    def _exchange(self, request: bytes, count: int, *, flush: bool = True, extra: int = 0) -> bytes:
        """Send ``request``; read exactly ``count`` bytes within the bound."""
        port = self._live()
        with serial_errors(self.port_name):
            if flush:
                port.reset_input_buffer()
            if request:
                port.write(request)
            bound = self._bound(len(request) + count + extra, len(request) + count)
            data = self._read_exact(port, count, self._clock.now() + bound)
            if len(data) < count:
                raise DeviceTimeoutError(
                    f"{self.port_name!r}: the Bus Pirate answered {len(data)} of {count}"
                    f" bytes in {bound:.3g} s (got {data.hex(' ')})"
                )
        return data

    def _read_exact(self, port: serial.SerialBase, count: int, deadline: float) -> bytes:
        return read_until_deadline(port, count, deadline, self._clock, self.response_timeout_s)
