"""The devices ``graspio emulate`` serves, built by the device registry from the parsed options
(tools/emulate_sensors.py), and the request log ``-v`` turns on.

Kept apart from the parsers so that ``graspio emulate --help`` and a refused option import no
firmware.
"""

from __future__ import annotations

import logging
import time
from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.emulators.device_options import Config, DeviceKind

log = logging.getLogger("graspio.emulate")
wire_log = logging.getLogger("graspio.emulate.wire")


class LoggedDevice:
    """``device`` with every chunk received and sent logged at debug level (``graspio -v``);
    anything else the host asks of the device is passed through."""

    def __init__(self, device: ByteDevice) -> None:
        self._device = device

    def advance_to(self, now_s: float) -> None:
        self._device.advance_to(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        wire_log.debug("%.6f <- %s", now_s, data.hex(" "))
        self._device.receive(data, now_s)

    def read_output(self, now_s: float) -> bytes:
        out = self._device.read_output(now_s)
        if out:
            wire_log.debug("%.6f -> %s", now_s, out.hex(" "))
        return out

    def next_event_s(self) -> float | None:
        return self._device.next_event_s()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._device, name)


def logged(device: ByteDevice) -> ByteDevice:
    """``device`` itself unless graspio's debug log is on: no cost when it is off."""
    return LoggedDevice(device) if wire_log.isEnabledFor(logging.DEBUG) else device


def build(kind: DeviceKind, config: Config) -> tuple[ByteDevice, int | None]:
    """``kind`` served alone on its analytic plant, and the line rate its pty starts at (None:
    the rate the firmware states)."""
    device = kind.standalone(config, time.monotonic())
    shown = ", ".join(f"{name}={value}" for name, value in config.items() if value is not None)
    log.info("%s: %s", kind.summary, shown)
    return device, kind.baud(config)
