"""Linux i2c-dev as an `I2CBus`, through smbus2's ``i2c_rdwr`` (specs reference §2.1).

SMBus calls carry an 8-bit command and cannot send the VL6180X's 16-bit index, so every
transfer is an I2C_RDWR ioctl of ``i2c_msg`` messages: one message for a write or a read, two
(write, then read, with a repeated start and one STOP) for write-then-read. Any kernel adapter
(an MCP2221 through hid-mcp2221, a Raspberry Pi's bus) appears as /dev/i2c-N.

Errors: errno 121 (EREMOTEIO) and 6 (ENXIO) mean the address or a byte was not acknowledged:
`I2CNackError`; 110 (ETIMEDOUT) is a `DeviceTimeoutError`; any other `OSError` (5 EIO bus error,
16 EBUSY, ...) is a `TransportError`. i2c-dev has no chip-enable outputs of its own; pass
``chip_enables`` (name -> callable taking the level) to drive GPIO lines from, say, gpiod.

smbus2 is imported when the bus is opened, not at module import, so graspio installs without
it (the ``i2c`` extra). Not testable here against a kernel device: the tests drive it through
stand-ins for ``SMBus`` and ``i2c_msg``.
"""

from __future__ import annotations

import errno
import importlib
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from graspio.drivers import checks
from graspio.drivers.errors import (
    CommandRangeError,
    DeviceNotFoundError,
    DeviceTimeoutError,
    I2CNackError,
    PortNotOpenError,
    TransportError,
)

NACK_ERRNOS = frozenset({errno.EREMOTEIO, errno.ENXIO})


class LinuxI2C:
    """``LinuxI2C(1)`` or ``LinuxI2C("/dev/i2c-1")``.

    ``smbus2_module`` replaces the smbus2 module (anything with ``SMBus`` and ``i2c_msg``): the
    seam the tests use.
    """

    def __init__(
        self,
        bus: int | str,
        *,
        chip_enables: Mapping[str, Callable[[bool], None]] | None = None,
        smbus2_module: Any = None,
    ) -> None:
        if smbus2_module is None:
            smbus2_module = importlib.import_module("smbus2")  # optional dependency, lazily
        self._i2c_msg: Any = smbus2_module.i2c_msg
        self.name = str(bus)
        self._chip_enables = dict(chip_enables or {})
        try:
            self._smbus: Any = smbus2_module.SMBus(bus)
        except FileNotFoundError as exc:
            raise DeviceNotFoundError(f"no I2C bus {bus}: {exc}") from exc
        except OSError as exc:
            raise TransportError(f"cannot open I2C bus {bus}: {exc}") from exc
        self._open = True

    @property
    def chip_enable_pins(self) -> tuple[str, ...]:
        return tuple(self._chip_enables)

    def set_chip_enable(self, pin: str, high: bool) -> None:
        try:
            drive = self._chip_enables[pin]
        except KeyError:
            raise CommandRangeError(f"{self.name} has no chip-enable pin {pin!r}") from None
        drive(bool(high))

    def write(self, address: int, data: bytes) -> None:
        address = checks.i2c_bus_address(address)
        self._transfer(address, [self._i2c_msg.write(address, bytes(data))])

    def read(self, address: int, count: int) -> bytes:
        address, count = checks.i2c_bus_address(address), checks.byte_count(count, 8192)
        msg = self._i2c_msg.read(address, count)
        self._transfer(address, [msg])
        return bytes(list(msg))

    def write_read(self, address: int, data: bytes, count: int) -> bytes:
        address, count = checks.i2c_bus_address(address), checks.byte_count(count, 8192)
        msg = self._i2c_msg.read(address, count)
        self._transfer(address, [self._i2c_msg.write(address, bytes(data)), msg])
        return bytes(list(msg))

    def close(self) -> None:
        if self._open:
            self._open = False
            self._smbus.close()

    def __enter__(self) -> LinuxI2C:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _transfer(self, address: int, msgs: Iterable[Any]) -> None:
        if not 0 <= address <= 0x7F:
            raise CommandRangeError(f"I2C address {address:#x} is not 7-bit")
        if not self._open:
            raise PortNotOpenError(f"I2C bus {self.name} is closed")
        try:
            self._smbus.i2c_rdwr(*msgs)
        except OSError as exc:
            if exc.errno in NACK_ERRNOS:
                raise I2CNackError(
                    f"no acknowledge from {address:#04x} on {self.name} ({exc})", address
                ) from exc
            if exc.errno == errno.ETIMEDOUT:
                raise DeviceTimeoutError(f"I2C bus {self.name} timed out: {exc}") from exc
            raise TransportError(f"I2C bus {self.name}: {exc}") from exc
