"""The Barrett BH8-280 in the world (sim-pybullet.md §1.1): the model `build_bh8280` makes (named
in `hands.HAND_MODELS`), on its wrist, feeding the ``barrett`` bus (`BH8280HandPlant`) and paper
000's fingertip ``proximity`` board (`BH8280ProximityPlant`). The geometry and its numbers are
in `bh8280_geometry`, the motors and TorqueSwitches in `bh8280_drive`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from graspio.emulators.world.bh8280_drive import HandDrive
from graspio.emulators.world.bh8280_geometry import BASE_COM_Z_M, PALM_Z_M, create_hand_body
from graspio.emulators.world.bh8280_plants import BH8280HandPlant, BH8280ProximityPlant
from graspio.emulators.world.engine import World
from graspio.emulators.world.scene import HandSpec, SceneError
from graspio.emulators.world.wrist import SimWrist

MODEL_NAME = "bh8-280"
DEVICES = ("barrett", "proximity")
_IDENTITY = (0.0, 0.0, 0.0, 1.0)


# -- the model ------------------------------------------------------------------------------------


class BH8280:
    """The hand in ``world``: ``body``, its ``wrist`` (tool frame at the palm surface) and the
    ``drive`` (motors and TorqueSwitches) the ``barrett`` plant commands."""

    name = MODEL_NAME

    def __init__(self, world: World, spec: HandSpec) -> None:
        if spec.options:
            unknown = ", ".join(sorted(spec.options))
            raise SceneError(f"the bh8-280 takes no [hand.options] (got {unknown})")
        self.world = world
        p = world.p
        tool_q = p.getQuaternionFromEuler([math.radians(a) for a in spec.rpy_deg])
        tool_p = [v / 1000.0 for v in spec.position_mm]
        inv_p, inv_q = p.invertTransform([0.0, 0.0, PALM_Z_M], _IDENTITY)
        base_p, base_q = p.multiplyTransforms(tool_p, tool_q, inv_p, inv_q)
        self.body = create_hand_body(world, base_p, base_q)
        world.register("bh8-280", self.body)
        self.wrist = SimWrist(world, self.body, tool_offset_m=(0.0, 0.0, PALM_Z_M))
        self.drive = HandDrive(world, self.body)

    def base_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The base frame now: (flange origin in the world, m; rotation base -> world)."""
        p = self.world.p
        com, orn = p.getBasePositionAndOrientation(self.body)
        rotation = np.asarray(p.getMatrixFromQuaternion(orn), dtype=np.float64).reshape(3, 3)
        return np.asarray(com, dtype=np.float64) - rotation[:, 2] * BASE_COM_Z_M, rotation

    def devices(self) -> tuple[str, ...]:
        return DEVICES

    def plant(self, device: str, options: Mapping[str, Any]) -> Any:
        if device == "barrett":
            return BH8280HandPlant(self, options)
        if device == "proximity":
            return BH8280ProximityPlant(self, options)
        raise SceneError(f"the BH8-280 feeds {', '.join(DEVICES)}, not {device!r}")


def build_bh8280(world: World, spec: HandSpec) -> BH8280:
    """`hands.HandBuilder` for ``model = "bh8-280"``: the hand open (every joint at 0, as the
    firmware powers up), its tool frame where ``spec`` puts it."""
    return BH8280(world, spec)
