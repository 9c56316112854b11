"""Objects built from primitives with real sizes, masses and surfaces (sim-pybullet.md §4).

A `Part` is one primitive (box, cylinder, capsule, sphere) placed in the object's frame; an
`ObjectSpec` is one rigid body of one or more parts (a bottle: a body and a neck), with its mass,
friction and what an optical sensor sees of it. Primitives, not meshes: faster, exact ray and
closest-point geometry, and they replay deterministically (§2.6). Lengths in the specs are mm
(as the papers give them), positions of bodies in the world in m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from graspio.emulators.world.engine import GROUP_ALL, GROUP_OBJECT, Surface, World

SHAPES = ("box", "cylinder", "capsule", "sphere")


@dataclass(frozen=True, slots=True)
class Part:
    """``size_mm``: box (x, y, z); cylinder and capsule (diameter, length along the part's z);
    sphere (diameter,). ``offset_mm`` and ``rpy_deg`` place the part in the object's frame."""

    shape: str
    size_mm: tuple[float, ...]
    offset_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        wanted = {"box": 3, "cylinder": 2, "capsule": 2, "sphere": 1}
        if self.shape not in wanted:
            raise ValueError(f"unknown shape {self.shape!r}; use one of {', '.join(SHAPES)}")
        if len(self.size_mm) != wanted[self.shape] or min(self.size_mm) <= 0:
            raise ValueError(
                f"a {self.shape} needs {wanted[self.shape]} positive sizes in mm, got "
                f"{self.size_mm!r}"
            )

    def height_mm(self) -> float:
        """Extent along the object's z when the part is not rotated."""
        if self.shape == "box":
            return self.size_mm[2]
        if self.shape == "cylinder":
            return self.size_mm[1]
        if self.shape == "capsule":
            return self.size_mm[1] + self.size_mm[0]
        return self.size_mm[0]


@dataclass(frozen=True, slots=True)
class ObjectSpec:
    """One rigid object. ``position_mm`` is where its frame sits in the world (z of its frame's
    origin above the world's floor); ``rpy_deg`` its orientation. ``fixed`` objects never move
    (a card on a stand). ``spinning_friction`` is a torsional friction coefficient in m (the
    torque per newton of normal force); set it for round objects (§2.6)."""

    name: str
    parts: tuple[Part, ...]
    mass_kg: float
    position_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    friction: float = 0.6
    spinning_friction: float = 0.001
    rolling_friction: float = 0.0
    reflectivity: float = 0.5
    transmissive: bool = False
    material: str = ""
    fixed: bool = False
    color: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.parts:
            raise ValueError(f"object {self.name!r} has no parts")
        if self.mass_kg < 0 or (self.mass_kg == 0 and not self.fixed):
            raise ValueError(f"mass_kg = {self.mass_kg} must be positive")
        if not 0.0 <= self.reflectivity <= 1.0:
            raise ValueError(f"reflectivity = {self.reflectivity} is outside [0, 1]")
        for key in ("friction", "spinning_friction", "rolling_friction"):
            if getattr(self, key) < 0:
                raise ValueError(f"{key} = {getattr(self, key)} must not be negative")

    def moved(
        self,
        position_mm: tuple[float, float, float] | None = None,
        rpy_deg: tuple[float, float, float] | None = None,
    ) -> ObjectSpec:
        return dataclasses.replace(
            self,
            position_mm=self.position_mm if position_mm is None else position_mm,
            rpy_deg=self.rpy_deg if rpy_deg is None else rpy_deg,
        )


def quaternion(world: World, rpy_deg: Sequence[float]) -> tuple[float, float, float, float]:
    q = world.p.getQuaternionFromEuler([math.radians(a) for a in rpy_deg])
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])


def _shape_args(part: Part) -> dict[str, Any]:
    s = [v / 1000.0 for v in part.size_mm]
    if part.shape == "box":
        return {"shapeType": 3, "halfExtents": [s[0] / 2, s[1] / 2, s[2] / 2]}  # GEOM_BOX
    if part.shape == "cylinder":
        return {"shapeType": 4, "radius": s[0] / 2, "length": s[1]}  # GEOM_CYLINDER
    if part.shape == "capsule":
        return {"shapeType": 7, "radius": s[0] / 2, "length": s[1]}  # GEOM_CAPSULE
    return {"shapeType": 2, "radius": s[0] / 2}  # GEOM_SPHERE


def _collision_shape(world: World, parts: Sequence[Part]) -> int:
    p = world.p
    one = parts[0]
    if len(parts) == 1 and one.offset_mm == (0.0, 0.0, 0.0) and one.rpy_deg == (0.0, 0.0, 0.0):
        args = _shape_args(parts[0])
        if "length" in args:  # createCollisionShape calls it height
            args["height"] = args.pop("length")
        return int(p.createCollisionShape(**args))
    many = [_shape_args(part) for part in parts]
    return int(
        p.createCollisionShapeArray(
            shapeTypes=[a["shapeType"] for a in many],
            halfExtents=[a.get("halfExtents", [0, 0, 0]) for a in many],
            radii=[a.get("radius", 0.0) for a in many],
            lengths=[a.get("length", 0.0) for a in many],
            collisionFramePositions=[[v / 1000.0 for v in part.offset_mm] for part in parts],
            collisionFrameOrientations=[quaternion(world, part.rpy_deg) for part in parts],
        )
    )


def _visual_shape(world: World, parts: Sequence[Part], color: Sequence[float]) -> int:
    p = world.p
    args = [_shape_args(part) for part in parts]
    return int(
        p.createVisualShapeArray(
            shapeTypes=[a["shapeType"] for a in args],
            halfExtents=[a.get("halfExtents", [0, 0, 0]) for a in args],
            radii=[a.get("radius", 0.0) for a in args],
            lengths=[a.get("length", 0.0) for a in args],
            rgbaColors=[list(color)] * len(parts),
            visualFramePositions=[[v / 1000.0 for v in part.offset_mm] for part in parts],
            visualFrameOrientations=[quaternion(world, part.rpy_deg) for part in parts],
        )
    )


def spawn(world: World, spec: ObjectSpec, *, group: int = GROUP_OBJECT) -> int:
    """Create ``spec`` in ``world``; returns the body id (registered under ``spec.name``)."""
    p = world.p
    collision = _collision_shape(world, spec.parts)
    visual = _visual_shape(world, spec.parts, spec.color)
    body = int(
        p.createMultiBody(
            baseMass=0.0 if spec.fixed else spec.mass_kg,
            baseCollisionShapeIndex=collision,
            baseVisualShapeIndex=visual,
            basePosition=[v / 1000.0 for v in spec.position_mm],
            baseOrientation=quaternion(world, spec.rpy_deg),
        )
    )
    p.changeDynamics(
        body,
        -1,
        lateralFriction=spec.friction,
        spinningFriction=spec.spinning_friction,
        rollingFriction=spec.rolling_friction,
        restitution=0.0,
    )
    p.setCollisionFilterGroupMask(body, -1, group, GROUP_ALL)
    world.register(
        spec.name, body, Surface(spec.material or spec.name, spec.reflectivity, spec.transmissive)
    )
    return body
