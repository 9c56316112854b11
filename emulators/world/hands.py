"""Hand models on the wrist: what each model builds and which device plants it feeds.

A model builder takes the world and the scene's `HandSpec` and returns a `HandModel`: the hand's
body, its `SimWrist`, and a plant per device it feeds (by the device names of `graspio emulate`:
``robotiq``, ``tactile-pads``, ``barrett``, ``proximity``, ``remodel-tactile``,
``remodel-proximity``, ...). Builders are named here and imported only when used, so a scene with a
2F-85 never loads the Barrett model.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any, Protocol

from graspio.emulators.world.engine import World
from graspio.emulators.world.scene import HandSpec, SceneError
from graspio.emulators.world.wrist import SimWrist


class HandModel(Protocol):
    name: str
    body: int
    wrist: SimWrist

    def devices(self) -> tuple[str, ...]:
        """The device names this hand feeds, in a sensible serving order."""
        ...

    def plant(self, device: str, options: Mapping[str, Any]) -> Any:
        """The plant object the ``device`` firmware reads (its own Protocol: GripperPlant,
        ContactPlant, HandPlant, ProximityPlant, ...). ``options`` are the scene's
        [devices.NAME] table. Raises SceneError for a device this hand does not have."""
        ...


HandBuilder = Callable[[World, HandSpec], HandModel]

HAND_MODELS: dict[str, str] = {
    "2f-85": "graspio.emulators.world.robotiq_2f85:build_2f85",
    "bh8-280": "graspio.emulators.world.bh8280:build_bh8280",
    "hand-e": "graspio.emulators.world.hande:build_hande",
}
"""Model name -> "module:function" of its builder."""


def build_hand(world: World, spec: HandSpec) -> HandModel:
    target = HAND_MODELS.get(spec.model.lower())
    if target is None:
        raise SceneError(
            f"unknown hand model {spec.model!r}; known: {', '.join(sorted(HAND_MODELS))}"
        )
    module_name, function = target.split(":")
    builder: HandBuilder = getattr(importlib.import_module(module_name), function)
    return builder(world, spec)
