"""What the two serial I2C bridges (Bus Pirate, USB-ISS) share: a port opened on demand.

No I/O in a constructor: `open` (or ``with``, or the first transfer through `_ensure_open`)
opens the port and enters the bridge's I2C mode (`_enter`, the bridge's own handshake); a bridge
whose handshake fails has its port closed again. After `close`, a transfer does not reopen
(`PortNotOpenError`); `open` does. Every call is made under ``_lock``.
"""

from __future__ import annotations

import threading
from types import TracebackType
from typing import Self

import serial
from graspio.drivers.errors import PortNotOpenError
from graspio.drivers.serial_link import close_quietly


class SerialBridge:
    """Base of a serial I2C bridge: subclasses give `_open_port`, `_enter` and `close`."""

    def __init__(self, port: str) -> None:
        self.port_name = port
        self._lock = threading.Lock()
        self._synced = False
        self._port: serial.SerialBase | None = None
        self._closed = False

    def open(self) -> None:
        """Open the port and enter I2C mode; the first transfer does it if nobody called this.
        Does nothing if already open; opens again after `close`."""
        with self._lock:
            self._closed = False
            self._ensure_open()

    def close(self) -> None:
        raise NotImplementedError

    def _open_port(self) -> serial.SerialBase:
        raise NotImplementedError

    def _enter(self) -> None:
        raise NotImplementedError

    def _ensure_open(self) -> None:
        """Under the lock: open the port and enter the mode unless open (or closed by `close`,
        which a transfer does not undo: `PortNotOpenError`)."""
        if self._port is not None:
            return
        if self._closed:
            raise PortNotOpenError(f"{self.port_name!r} is closed")
        self._port = self._open_port()
        self._synced = False
        try:
            self._enter()
        except BaseException:
            self._close_port()
            raise

    def _live(self) -> serial.SerialBase:
        if self._port is None:
            raise PortNotOpenError(f"{self.port_name!r} is closed")
        return self._port

    def _close_port(self) -> None:
        port, self._port = self._port, None
        close_quietly(port, self.port_name)

    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
