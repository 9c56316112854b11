"""Every serial driver against a silent port: a real pseudo-terminal with nothing answering.

Issue 11: a NaN timeout passed ``x <= 0`` and turned a stated bound into an endless busy wait
(``RobotiqGripper(link, response_timeout_s=nan).open()`` against a stopped daemon never
returned). Here each serial driver family, built with valid timeouts, ends its first exchange
with `DeviceTimeoutError` within a generous bound; built with ``nan``, it is refused with
`CommandRangeError` before the port is opened or any byte is written.
"""

from __future__ import annotations

import math
import os
import select
import time
import tty
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import pytest
from graspio.drivers.errors import CommandRangeError, DeviceTimeoutError
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads

pytestmark = pytest.mark.slow

BOUND_S = 30.0
"""Far above every timeout below (at most a few seconds of retries): a wait that is bounded
ends well within it on any machine; an unbounded one never ends."""


@dataclass
class SilentPort:
    """A pty pair: the driver opens ``path`` (the slave); nothing ever writes to the master."""

    path: str
    master: int

    def written(self) -> bytes:
        """What the driver wrote so far (read from the master without waiting)."""
        data = b""
        while select.select([self.master], [], [], 0)[0]:
            try:
                chunk = os.read(self.master, 4096)
            except OSError:  # EIO: no slave open any more
                break
            if not chunk:
                break
            data += chunk
        return data


@pytest.fixture
def silent_port() -> Iterator[SilentPort]:
    master, slave = os.openpty()
    tty.setraw(slave)  # no echo or line discipline between the driver and the master
    try:
        yield SilentPort(os.ttyname(slave), master)
    finally:
        os.close(slave)
        os.close(master)


def _first_exchange(driver: Any) -> None:
    """What each driver does first that needs an answer: open() (no constructor does I/O)."""
    try:
        driver.open()
    finally:
        driver.close()


@dataclass(frozen=True)
class Family:
    name: str
    build: Callable[[str, float], Any]
    """The driver on ``path`` with its response timeout(s) set to the given value."""


FAMILIES = [
    Family(
        "robotiq",
        lambda path, t: RobotiqGripper(path, response_timeout_s=t, activation_timeout_s=1.0),
    ),
    Family("proximity", lambda path, t: ProximityBoard(path, response_timeout_s=t)),
    Family("tactile-pads", lambda path, t: TactilePads(path, response_timeout_s=t)),
    Family(
        "remodel-tactile",
        lambda path, t: RemodelTactileFinger(path, reply_timeout_s=t, open_timeout_s=t),
    ),
    Family(
        "remodel-proximity",
        lambda path, t: RemodelProximityFinger(path, reply_timeout_s=t, open_timeout_s=t),
    ),
    Family("buspirate", lambda path, t: BusPirateI2C(path, response_timeout_s=t)),
    Family("usb-iss", lambda path, t: UsbIssI2C(path, response_timeout_s=t)),
]


@pytest.mark.parametrize("family", FAMILIES, ids=[family.name for family in FAMILIES])
def test_a_silent_port_ends_in_a_device_timeout_within_the_bound(
    family: Family, silent_port: SilentPort
) -> None:
    started = time.monotonic()
    with pytest.raises(DeviceTimeoutError):
        _first_exchange(family.build(silent_port.path, 0.2))
    assert time.monotonic() - started < BOUND_S
    assert silent_port.written()  # it did ask: the timeout is the silence's, not a refusal


@pytest.mark.parametrize("family", FAMILIES, ids=[family.name for family in FAMILIES])
@pytest.mark.parametrize("timeout_s", [math.nan, math.inf, -1.0, 0.0])
def test_a_timeout_that_is_no_bound_is_refused_before_anything_is_written(
    family: Family, timeout_s: float, silent_port: SilentPort
) -> None:
    with pytest.raises(CommandRangeError, match="timeout"):
        family.build(silent_port.path, timeout_s)
    assert silent_port.written() == b""
