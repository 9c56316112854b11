"""An FTDI FT232H (MPSSE) as an `I2CBus`, through pyftdi (specs reference §2.2).

``I2cController().configure(url, frequency=...)``, then one ``I2cPort`` per address from
``get_port``: ``write`` (START, address+W, data, STOP), ``read`` and ``exchange`` (write, repeated
START, read, STOP). pyftdi retries a NACKed transaction three times by default; that is set to
one try here, because a repeated SYSRANGE__START toggles a VL6180X's continuous mode (§1.10).

Chip enables: FT232H pins above AD2 can be GPIO outputs (AD3 = bit 3 ... AC7 = bit 15; AD7 is
taken when clock stretching is on). Pass ``chip_enables`` as name -> bit, for example
``{"CE0": 4, "CE1": 5}``; they are made outputs, driven low at open.

Errors: pyftdi's ``I2cNackError`` -> `I2CNackError`, ``I2cTimeoutError`` -> `DeviceTimeoutError`,
other ``I2cIOError`` / USB / FTDI errors (all ``OSError``) -> `TransportError`.

pyftdi is imported when the bus is opened, not at module import (the ``i2c`` extra). USB cannot
be emulated here: the tests drive this class through a stand-in ``I2cController``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from graspio.drivers import checks
from graspio.drivers.errors import (
    CommandRangeError,
    DeviceTimeoutError,
    I2CNackError,
    PortNotOpenError,
    TransportError,
)

DEFAULT_URL = "ftdi://ftdi:232h/1"
FIRST_GPIO_BIT = 3  # b0 SCL, b1 SDA out, b2 SDA in
_T = TypeVar("_T")


class FtdiI2C:
    """``FtdiI2C("ftdi://ftdi:232h/1", frequency_hz=100_000, chip_enables={"CE0": 4})``.

    ``i2c_module`` replaces ``pyftdi.i2c`` (anything with ``I2cController``, ``I2cNackError``,
    ``I2cTimeoutError``): the seam the tests use.
    """

    def __init__(
        self,
        url: str = DEFAULT_URL,
        *,
        frequency_hz: float = 100_000.0,
        clockstretching: bool = False,
        chip_enables: Mapping[str, int] | None = None,
        i2c_module: Any = None,
    ) -> None:
        frequency_hz = checks.finite_in_range("frequency_hz", frequency_hz, 1.0, 3.4e6, unit="Hz")
        if i2c_module is None:
            i2c_module = importlib.import_module("pyftdi.i2c")  # optional dependency, lazily
        self._mod: Any = i2c_module
        self.url = url
        self._pins = dict(chip_enables or {})
        for name, bit in self._pins.items():
            if not FIRST_GPIO_BIT <= bit <= 15 or (clockstretching and bit == 7):
                raise CommandRangeError(f"chip-enable {name!r}: bit {bit} is not a free GPIO")
        self._levels = 0
        self._ports: dict[int, Any] = {}
        self._ctrl: Any = i2c_module.I2cController()
        self._open = False
        self._call(
            lambda: self._ctrl.configure(
                url, frequency=float(frequency_hz), clockstretching=clockstretching
            ),
            None,
        )
        self._open = True
        self._gpio: Any = None
        try:
            self._ctrl.set_retry_count(1)
            if self._pins:
                mask = sum(1 << bit for bit in self._pins.values())
                self._gpio = self._call(self._ctrl.get_gpio, None)
                self._call(lambda: self._gpio.set_direction(mask, mask), None)
                self._call(lambda: self._gpio.write(0), None)
        except BaseException:
            self.close()
            raise

    @property
    def chip_enable_pins(self) -> tuple[str, ...]:
        return tuple(self._pins)

    def set_chip_enable(self, pin: str, high: bool) -> None:
        try:
            bit = self._pins[pin]
        except KeyError:
            raise CommandRangeError(f"{self.url} has no chip-enable pin {pin!r}") from None
        self._check_open()
        levels = self._levels | 1 << bit if high else self._levels & ~(1 << bit)
        self._call(lambda: self._gpio.write(levels), None)
        self._levels = levels

    def write(self, address: int, data: bytes) -> None:
        address = checks.i2c_bus_address(address)
        port = self._port(address)
        self._call(lambda: port.write(bytes(data)), address)

    def read(self, address: int, count: int) -> bytes:
        address, count = checks.i2c_bus_address(address), checks.byte_count(count, 65535)
        port = self._port(address)
        return bytes(self._call(lambda: port.read(count), address))

    def write_read(self, address: int, data: bytes, count: int) -> bytes:
        address, count = checks.i2c_bus_address(address), checks.byte_count(count, 65535)
        port = self._port(address)
        return bytes(self._call(lambda: port.exchange(bytes(data), count), address))

    def close(self) -> None:
        if self._open:
            self._open = False
            self._ports.clear()
            self._ctrl.close()

    def __enter__(self) -> FtdiI2C:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _port(self, address: int) -> Any:
        if not 0 <= address <= 0x7F:
            raise CommandRangeError(f"I2C address {address:#x} is not 7-bit")
        self._check_open()
        if address not in self._ports:
            self._ports[address] = self._call(lambda: self._ctrl.get_port(address), address)
        return self._ports[address]

    def _check_open(self) -> None:
        if not self._open:
            raise PortNotOpenError(f"FTDI I2C {self.url} is closed")

    def _call(self, action: Callable[[], _T], address: int | None) -> _T:
        where = self.url if address is None else f"{address:#04x} on {self.url}"
        try:
            return action()
        except self._mod.I2cNackError as exc:
            raise I2CNackError(f"no acknowledge from {where} ({exc})", address or 0) from exc
        except self._mod.I2cTimeoutError as exc:
            raise DeviceTimeoutError(f"FTDI I2C {where} timed out: {exc}") from exc
        except OSError as exc:
            raise TransportError(f"FTDI I2C {where}: {exc}") from exc
        except ValueError as exc:  # pyftdi's bad URL / bad argument
            raise TransportError(f"FTDI I2C {where}: {exc}") from exc
