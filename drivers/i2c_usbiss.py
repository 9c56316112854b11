"""A Devantech USB-ISS in I2C mode as an `I2CBus` (specs reference §2.5).

Opening waits for the line to be quiet (the module drops a partial command after a gap), checks
the module id (``5A 01`` -> 7), then sets I2C mode at ``speed_khz`` (``5A 02``, the hardware
controller where it has the speed) with I/O1 and I/O2 as outputs, high: they are the
chip-enable pins ``IO1`` and ``IO2`` (in I2C mode I/O3 and I/O4 are SDA and SCL), driven by
SETPINS (0x63).

Transfers, one command each:

- ``write``: I2C_AD2 when there are at least 3 bytes (a 16-bit register index and data: the
  VL6180X write exactly), else I2C_AD0; an empty write is an I2C_TEST probe. The answer is one
  byte, 0x00 = NACK.
- ``read`` and ``write_read``: I2C_DIRECT (START, address+W, data, RESTART, address+R, reads,
  NACK before the last, STOP): a true repeated start, and a NACK is reported (``00 01``), which
  an I2C_AD1/AD2 read does not do (it answers n bytes whatever happened).

The USB-ISS reports that some byte was refused, not which: after a NACK the driver probes the
address with I2C_TEST, and raises `I2CNackError` with code 0 if nobody answers there, else code 1
("a data byte"). Limits: 61 bytes per write, 62 per read (`CommandRangeError` before sending). A
command that is not answered within ``response_timeout_s`` plus its bus time raises
`DeviceTimeoutError` (the next call first lets the line go quiet); a lost port raises
`DisconnectedError`. ``close`` releases IO1 and IO2 (digital inputs: the boards pull CE up).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import serial
from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import (
    CommandRangeError,
    DeviceRejectedError,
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
from graspio.protocols import usb_iss as iss

PINS = ("IO1", "IO2")
RESPONSE_TIMEOUT_S = 0.2
QUIET_S = 0.025
"""Silence before the first command, and after a failed one: longer than the module's gap."""
MAX_WRITE = 2 + iss.AD2_MAX_WRITE
_LINE_BAUD = 9600  # a CDC device ignores it; the usb_iss library opens at 9600


class UsbIssI2C(SerialBridge):
    """``UsbIssI2C("/dev/ttyACM0")``: open, set I2C mode, serve `I2CBus` calls."""

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None = None,
        speed_khz: int = 100,
        response_timeout_s: float = RESPONSE_TIMEOUT_S,
    ) -> None:
        speed_khz = checks.integral_in_range("speed_khz", speed_khz, 1, 1000)
        response_timeout_s = checks.timeout_s("response_timeout_s", response_timeout_s)
        self._mode = iss.i2c_mode(speed_khz)  # CommandRangeError before any I/O
        super().__init__(port)
        self.speed_khz = speed_khz
        self.response_timeout_s = response_timeout_s
        self._clock: Clock = clock or REAL_CLOCK
        self._levels = 0b11  # IO1, IO2 high
        self.firmware: int | None = None

    # -- I2CBus --------------------------------------------------------------------------------
    @property
    def chip_enable_pins(self) -> tuple[str, ...]:
        return PINS

    def set_chip_enable(self, pin: str, high: bool) -> None:
        if pin not in PINS:
            raise CommandRangeError(f"the USB-ISS chip-enable pins are {PINS}, not {pin!r}")
        bit = 1 << PINS.index(pin)
        levels = self._levels & ~bit | (bit if high else 0)
        with self._lock:
            self._run(iss.set_pins(levels), 1, lambda r: r == bytes((iss.ACK,)), "SETPINS")
            self._levels = levels

    def write(self, address: int, data: bytes) -> None:
        address = checks.i2c_bus_address(address)
        data = bytes(data)
        if len(data) > MAX_WRITE:
            raise CommandRangeError(f"the USB-ISS writes at most {MAX_WRITE} bytes at once")
        if not data:
            request = iss.probe(address)
        elif len(data) >= 3:
            request = iss.ad2_write(address, int.from_bytes(data[:2], "big"), data[2:])
        else:
            request = iss.ad0_write(address, data)
        with self._lock:
            reply = self._run(request, 1, lambda r: True, "I2C write")
            if reply[0] == iss.NACK:
                self._raise_nack(address, data)

    def read(self, address: int, count: int) -> bytes:
        address, count = (
            checks.i2c_bus_address(address),
            checks.byte_count(count, iss.DIRECT_MAX_READ),
        )
        return self.write_read(address, b"", count) if count else self._probe_only(address)

    def write_read(self, address: int, data: bytes, count: int) -> bytes:
        address, count = (
            checks.i2c_bus_address(address),
            checks.byte_count(count, iss.DIRECT_MAX_READ),
        )
        data = bytes(data)
        if len(data) > MAX_WRITE:
            raise CommandRangeError(f"the USB-ISS writes at most {MAX_WRITE} bytes at once")
        request = iss.direct_transfer(address, data, count)  # CommandRangeError past 62
        with self._lock:
            header = self._run(request, 2, lambda r: r[0] in (iss.ACK, iss.NACK), "I2C_DIRECT")
            if header[0] == iss.NACK:
                if header[1] == iss.DirectError.DEVICE_ERROR:
                    self._raise_nack(address, data)
                self._synced = False
                raise DeviceRejectedError(f"I2C_DIRECT refused: {_direct_error(header[1])}",
                                          header[1])  # fmt: skip
            if header[1] != count:
                self._synced = False
                raise ProtocolError(f"I2C_DIRECT read {header[1]} bytes, asked {count}")
            return self._exchange(b"", count, flush=False)

    def _open_port(self) -> serial.SerialBase:
        return open_serial(self.port_name, baudrate=_LINE_BAUD)

    def close(self) -> None:
        """Release IO1 and IO2 (inputs), then close the port. Safe to call twice."""
        with self._lock:
            self._closed = True  # a transfer after this does not reopen
            if self._port is None:
                return
            release = iss.set_i2c_mode(self.speed_khz, (iss.IOType.DIGITAL_INPUT,) * 2)
            with contextlib.suppress(GraspioError):  # a bridge gone or silent: nothing to tidy
                self._exchange(release, 2)
            self._close_port()

    # -- internals -----------------------------------------------------------------------------
    def _enter(self) -> None:
        self._quiet()
        version = iss.IssVersion.decode(self._exchange(iss.VERSION_REQUEST, 3))
        if version.module_id != iss.MODULE_ID:
            raise ProtocolError(
                f"{self.port_name!r}: module id {version.module_id} is not a USB-ISS (7)"
            )
        self.firmware = version.firmware
        io1, io2 = (
            iss.IOType.OUTPUT_HIGH if self._levels >> i & 1 else iss.IOType.OUTPUT_LOW
            for i in range(2)
        )
        io = iss.io_type_byte((io1, io2, iss.IOType.OUTPUT_LOW, iss.IOType.OUTPUT_LOW))
        request = iss.set_mode(self._mode, bytes((io,)))
        reply = self._exchange(request, 2)
        if reply[0] != iss.ACK:
            raise DeviceRejectedError(f"the USB-ISS refused I2C mode: {reply.hex(' ')}", reply[1])
        self._synced = True

    def _probe_only(self, address: int) -> bytes:
        with self._lock:
            if self._run(iss.probe(address), 1, lambda r: True, "I2C_TEST")[0] == iss.NACK:
                raise I2CNackError(f"I2C 0x{address:02X} did not acknowledge", address, 0)
        return b""

    def _raise_nack(self, address: int, data: bytes) -> None:
        present = bool(data) and self._run(iss.probe(address), 1, lambda r: True, "I2C_TEST")[0]
        if present:
            raise I2CNackError(f"I2C 0x{address:02X} refused a data byte", address, 1)
        raise I2CNackError(f"I2C 0x{address:02X} did not acknowledge its address", address, 0)

    def _run(self, request: bytes, count: int, valid: Callable[[bytes], bool], what: str) -> bytes:
        """One command: resynchronise first if the last one failed, send, check the answer."""
        self._ensure_open()
        if not self._synced:
            self._enter()
        try:
            reply = self._exchange(request, count)
        except DeviceTimeoutError:
            self._synced = False
            raise
        if not valid(reply):
            self._synced = False
            raise ProtocolError(f"{what}: unexpected answer {reply.hex(' ')}")
        return reply

    def _quiet(self) -> None:
        """Let the module's gap pass, so a partial command it holds is dropped; flush."""
        port = self._live()
        with serial_errors(self.port_name):
            self._clock.sleep(QUIET_S)
            port.reset_input_buffer()

    def _exchange(self, request: bytes, count: int, *, flush: bool = True) -> bytes:
        port = self._live()
        bound = self.response_timeout_s + (len(request) + count) * 9 / (self.speed_khz * 1e3)
        with serial_errors(self.port_name):
            if flush:
                port.reset_input_buffer()
            if request:
                port.write(request)
            deadline = self._clock.now() + bound
            data = read_until_deadline(port, count, deadline, self._clock, self.response_timeout_s)
            if len(data) < count:
                raise DeviceTimeoutError(
                    f"{self.port_name!r}: the USB-ISS answered {len(data)} of {count} bytes"
                    f" in {bound:.3g} s"
                )
        return data


def _direct_error(code: int) -> str:
    try:
        return iss.DirectError(code).name.lower().replace("_", " ")
    except ValueError:
        return f"code {code:#04x}"
