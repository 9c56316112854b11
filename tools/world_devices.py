"""Devices fed by a world: each emulator built with the plant its hand model gives it.

The devices and their options are the device registry's (`graspio.emulators.registry`): a
device a world can feed is a kind with ``world`` set; its scene table ``[devices.NAME]`` takes
the kind's scene options (the firmware's, and those of the world's plant for it, which
emulators/world reads). An unknown key or a bad value is a `SceneError` naming the table and
listing the device's options, so a typo in a scene file is an error rather than a silent
default. Every builder returns a `ByteDevice` a pty or an in-process port can serve (the
Barrett bus is wrapped as its SLCAN adapter).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.emulators.device_options import SCENE, Config, DeviceKind
from graspio.emulators.registry import KINDS
from graspio.emulators.world.scene import SceneError
from graspio.protocols.errors import CommandRangeError

DEVICES: dict[str, DeviceKind] = {name: kind for name, kind in KINDS.items() if kind.world}
"""The world-fed devices, in the registry's order."""


def scene_config(name: str, options: Mapping[str, Any]) -> Config:
    """``[devices.NAME]`` checked against the registry's schema, defaults filled in."""
    kind = DEVICES.get(name)
    if kind is None:
        raise SceneError(f"no world-fed device {name!r}; known: {', '.join(DEVICES)}")
    try:
        return kind.config(options, SCENE)
    except CommandRangeError as err:
        raise SceneError(f"[devices.{name}]: {err}") from None


def build_device(
    name: str, plant: Any, options: Mapping[str, Any], *, timing: str, start_s: float, seed: int
) -> ByteDevice:
    config = scene_config(name, options)
    return DEVICES[name].build(config, plant, timing, start_s, seed)
