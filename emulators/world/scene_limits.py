"""The limits every scene must keep, checked before anything is built.

A scene is configuration a daemon builds at full CPU: 20,000 overlapping spheres or a 2 km wire
once kept a world daemon building for 50 minutes, and ``mass_kg = nan`` or an infinite position
reached pybullet unchecked. `check_scene` refuses such a scene with a `SceneError` naming the
body, the key, its value and the limit. The limits (lengths mm, masses kg):

==========================  =====================================================
objects                     at most `MAX_OBJECTS`, each of at most `MAX_PARTS` parts
wires                       at most `MAX_WIRES`; ``length_mm`` in (0, `MAX_WIRE_LENGTH_MM`];
                            ``segments`` in 2..`MAX_WIRE_SEGMENTS`; ``diameter_mm`` in
                            (0, `MAX_WIRE_DIAMETER_MM`]; ``lifted_mm`` in [0, `MAX_LIFT_MM`]
bodies                      objects + wire segments at most `MAX_BODIES`
part and table sizes        finite, in (0, `MAX_SIZE_MM`]
positions, offsets          finite, each coordinate within +-`MAX_POSITION_MM`
angles                      finite
masses                      finite; objects in (0, `MAX_MASS_KG`] (0 allowed when fixed),
                            wires in (0, `MAX_WIRE_MASS_KG`]
frictions                   finite, in [0, `MAX_FRICTION`]
reflectivity, colour        finite, in [0, 1]
free objects                no two start inside each other: their frames at least a quarter
                            of the smaller one's smallest part size apart (`_apart`)
==========================  =====================================================

The last rule is about time, not numbers: 100 balls started at one point made pybullet's first
step take 10 s, one C call in which no signal can be served, so the build could not be stopped.

The numbers are generous for a grasping bench (the shipped scenes use at most 6 objects, 3
wires of 20 segments, 300 mm wires) and small enough that building and settling the largest
legal scene takes seconds, not minutes.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

from graspio.emulators.world.objects import ObjectSpec
from graspio.emulators.world.scene import SceneError, WireSpec

if TYPE_CHECKING:
    from graspio.emulators.world.scene import Scene

MAX_OBJECTS = 100
MAX_PARTS = 16
MAX_WIRES = 10
MAX_WIRE_SEGMENTS = 200
MAX_BODIES = 500
MAX_WIRE_LENGTH_MM = 2000.0
MAX_WIRE_DIAMETER_MM = 50.0
MAX_LIFT_MM = 1000.0
MAX_SIZE_MM = 5000.0
MAX_POSITION_MM = 5000.0
MAX_MASS_KG = 100.0
MAX_WIRE_MASS_KG = 10.0
MAX_FRICTION = 10.0


def _number(what: str, key: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SceneError(f"{what}: {key} = {value!r} is not a number")
    if not math.isfinite(value):
        raise SceneError(f"{what}: {key} = {value} must be finite")
    return float(value)


def _within(
    what: str, key: str, value: float, low: float, high: float, *, open_low: bool = False
) -> None:
    v = _number(what, key, value)
    if v > high or v < low or (open_low and v == low):
        bracket = "(" if open_low else "["
        raise SceneError(f"{what}: {key} = {value} is outside {bracket}{low:g}, {high:g}]")


def _coordinates(what: str, key: str, values: Iterable[float], limit: float) -> None:
    for axis, value in zip("xyz", values, strict=False):
        _within(what, f"{key}[{axis}]", value, -limit, limit)


def _angles(what: str, key: str, values: Iterable[float]) -> None:
    for axis, value in zip(("roll", "pitch", "yaw"), values, strict=False):
        _number(what, f"{key}[{axis}]", value)


def _count(what: str, key: str, value: int, limit: int) -> None:
    if value > limit:
        raise SceneError(f"{what}: {value} {key} is more than the limit of {limit}")


def check_object(spec: ObjectSpec, what: str) -> None:
    _count(what, "parts", len(spec.parts), MAX_PARTS)
    for i, part in enumerate(spec.parts):
        for j, size in enumerate(part.size_mm):
            _within(what, f"part {i} size_mm[{j}]", size, 0.0, MAX_SIZE_MM, open_low=True)
        _coordinates(what, f"part {i} offset_mm", part.offset_mm, MAX_SIZE_MM)
        _angles(what, f"part {i} rpy_deg", part.rpy_deg)
    _within(what, "mass_kg", spec.mass_kg, 0.0, MAX_MASS_KG, open_low=not spec.fixed)
    _coordinates(what, "position_mm", spec.position_mm, MAX_POSITION_MM)
    _angles(what, "rpy_deg", spec.rpy_deg)
    for key in ("friction", "spinning_friction", "rolling_friction"):
        _within(what, key, getattr(spec, key), 0.0, MAX_FRICTION)
    _within(what, "reflectivity", spec.reflectivity, 0.0, 1.0)
    for i, channel in enumerate(spec.color):
        _within(what, f"color[{i}]", channel, 0.0, 1.0)


def check_wire(spec: WireSpec, what: str) -> None:
    _within(what, "length_mm", spec.length_mm, 0.0, MAX_WIRE_LENGTH_MM, open_low=True)
    if not 2 <= spec.segments <= MAX_WIRE_SEGMENTS:
        raise SceneError(f"{what}: segments = {spec.segments} is outside 2..{MAX_WIRE_SEGMENTS}")
    _within(what, "diameter_mm", spec.diameter_mm, 0.0, MAX_WIRE_DIAMETER_MM, open_low=True)
    _within(what, "mass_kg", spec.mass_kg, 0.0, MAX_WIRE_MASS_KG, open_low=True)
    _within(what, "lifted_mm", spec.lifted_mm, 0.0, MAX_LIFT_MM)
    _coordinates(what, "start_mm", spec.start_mm, MAX_POSITION_MM)
    _number(what, "yaw_deg", spec.yaw_deg)
    _within(what, "friction", spec.friction, 0.0, MAX_FRICTION)
    _within(what, "reflectivity", spec.reflectivity, 0.0, 1.0)


def check_scene(scene: Scene) -> None:
    """Refuse ``scene`` with a `SceneError` if it passes any limit in this module's table."""
    source = scene.source or f"scene {scene.name!r}"
    _count(source, "objects", len(scene.objects), MAX_OBJECTS)
    _count(source, "wires", len(scene.wires), MAX_WIRES)
    bodies = len(scene.objects) + sum(w.segments for w in scene.wires if w.segments > 0)
    _count(source, "bodies (objects + wire segments)", bodies, MAX_BODIES)
    if scene.table is not None:
        for j, size in enumerate(scene.table.size_mm):
            _within(f"{source} table", f"size_mm[{j}]", size, 0.0, MAX_SIZE_MM, open_low=True)
        _within(f"{source} table", "friction", scene.table.friction, 0.0, MAX_FRICTION)
        _within(f"{source} table", "reflectivity", scene.table.reflectivity, 0.0, 1.0)
    if scene.hand is not None:
        _coordinates(f"{source} hand", "position_mm", scene.hand.position_mm, MAX_POSITION_MM)
        _angles(f"{source} hand", "rpy_deg", scene.hand.rpy_deg)
    for spec in scene.objects:
        check_object(spec, f"{source} object {spec.name!r}")
    _apart(source, scene.objects)
    for wire in scene.wires:
        check_wire(wire, f"{source} wire {wire.name!r}")


def _apart(source: str, objects: Iterable[ObjectSpec]) -> None:
    """Refuse two free objects whose frames start within a quarter of the smaller one's smallest
    part size of each other: one starts inside the other, and the solver's first step would
    spend seconds pushing them apart (see the module docstring)."""
    free = [(spec, min(min(part.size_mm) for part in spec.parts)) for spec in objects]
    free = [(spec, size) for spec, size in free if not spec.fixed]
    for i, (a, size_a) in enumerate(free):
        for b, size_b in free[i + 1 :]:
            apart_mm = math.dist(a.position_mm, b.position_mm)
            least_mm = min(size_a, size_b) / 4
            if apart_mm < least_mm:
                raise SceneError(
                    f"{source}: objects {a.name!r} and {b.name!r} start inside each other "
                    f"({apart_mm:.1f} mm apart, less than {least_mm:.1f} mm); move one"
                )
