"""Emulators that ``graspio://KIND?query`` URLs can build on demand, with no daemon and no pty.

The kinds and their query keys are the registry's (`graspio.emulators.registry.KINDS`, those
with ``url`` set): robotiq, proximity, tactile-pads, remodel-tactile, remodel-proximity,
buspirate, usb-iss. A key is an option's name and means what ``graspio emulate``'s flag of the
same name means (``object_mm`` is ``--object-mm``); repeatable options (``slave_id``,
``vl6180x``) may be given several times.

``register_builtin_devices()`` (explicit, never an import side effect) makes, for example,
``serial.serial_for_url("graspio://robotiq?model=Hand-E&object_mm=30")`` open a fresh emulated
gripper private to that port, on the wall clock. An unknown key or a bad value is refused with
the registry's words (`OptionError`, a `CommandRangeError`), before anything is built.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from graspio.emulators.device import ByteDevice
from graspio.emulators.device_options import DeviceKind
from graspio.emulators.hosts.inprocess import (
    SteppableClock,
    register_factory,
    unregister_factory,
)
from graspio.emulators.registry import KINDS

Factory = Callable[[dict[str, list[str]]], tuple[ByteDevice, SteppableClock | None]]


def url_factory(kind: DeviceKind) -> Factory:
    """``kind`` built from a URL query, on the wall clock (no simulated clock)."""

    def factory(query: dict[str, list[str]]) -> tuple[ByteDevice, SteppableClock | None]:
        return kind.standalone(kind.from_query(query), time.monotonic()), None

    return factory


BUILTIN: dict[str, Factory] = {name: url_factory(k) for name, k in KINDS.items() if k.url}


def register_builtin_devices() -> None:
    """Let ``graspio://KIND?...`` build emulators on demand (idempotent)."""
    for kind, factory in BUILTIN.items():
        register_factory(kind, factory)


def unregister_builtin_devices() -> None:
    for kind in BUILTIN:
        unregister_factory(kind)
