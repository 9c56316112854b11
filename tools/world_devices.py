"""Devices fed by a world: each emulator built with the plant its hand model gives it.

`DEVICES` maps a device name (as `graspio emulate` names it) to a builder taking the world's
plant for it, the scene's [devices.NAME] options, the timing profile, the host time it powers up
at and a seed. Every builder returns a `ByteDevice` a pty or an in-process port can serve (the
Barrett bus is wrapped as its SLCAN adapter). Options a device does not know are refused, so a
typo in a scene file is an error rather than a silent default.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.firmware.proximity_board import proximity_board
from graspio.emulators.firmware.remodel_proximity import remodel_proximity
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.firmware.tactile_pads import tactile_pads
from graspio.emulators.hosts.slcan_device import SlcanDevice
from graspio.emulators.world.scene import SceneError

Builder = Callable[[Any, Mapping[str, Any], str, float, int], ByteDevice]


def _only(device: str, options: Mapping[str, Any], allowed: set[str]) -> None:
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise SceneError(f"[devices.{device}]: unknown option(s) {', '.join(unknown)}")


def _robotiq(
    plant: Any, options: Mapping[str, Any], timing: str, start_s: float, seed: int
) -> ByteDevice:
    _only("robotiq", options, {"model", "slave_id"})
    model = str(options.get("model", "2F-85"))
    slave = int(options.get("slave_id", 9))
    return robotiq_bus({slave: model}, plant=plant, timing=timing, start_s=start_s)


def _tactile_pads(
    plant: Any, options: Mapping[str, Any], timing: str, start_s: float, seed: int
) -> ByteDevice:
    _only("tactile-pads", options, {"pads"})  # the pads' physics is the hand's ([hand.options])
    return tactile_pads(
        pads=int(options.get("pads", 2)),
        plant=plant,
        timing=timing,
        start_s=start_s,
        noise_seed=seed,
    )


def _barrett(
    plant: Any, options: Mapping[str, Any], timing: str, start_s: float, seed: int
) -> ByteDevice:
    _only("barrett", options, {"firmware", "tactile", "ft"})
    bus = barrett_bus(
        firmware=int(options.get("firmware", 175)),
        tactile=bool(options.get("tactile", True)),
        ft=bool(options.get("ft", True)),
        plant=plant,
        timing=timing,
        start_s=start_s,
    )
    return SlcanDevice(bus)


def _proximity(
    plant: Any, options: Mapping[str, Any], timing: str, start_s: float, seed: int
) -> ByteDevice:
    return proximity_board(plant=plant, timing=timing, start_s=start_s, noise_seed=seed)


def _remodel_tactile(
    plant: Any, options: Mapping[str, Any], timing: str, start_s: float, seed: int
) -> ByteDevice:
    return remodel_tactile(plant=plant, timing=timing, start_s=start_s, seed=seed)


def _remodel_proximity(
    plant: Any, options: Mapping[str, Any], timing: str, start_s: float, seed: int
) -> ByteDevice:
    return remodel_proximity(plant=plant, timing=timing, start_s=start_s, seed=seed)


DEVICES: dict[str, Builder] = {
    "robotiq": _robotiq,
    "tactile-pads": _tactile_pads,
    "barrett": _barrett,
    "proximity": _proximity,
    "remodel-tactile": _remodel_tactile,
    "remodel-proximity": _remodel_proximity,
}


def build_device(
    name: str, plant: Any, options: Mapping[str, Any], *, timing: str, start_s: float, seed: int
) -> ByteDevice:
    builder = DEVICES.get(name)
    if builder is None:
        raise SceneError(f"no world-fed device {name!r}; known: {', '.join(DEVICES)}")
    return builder(plant, options, timing, start_s, seed)
