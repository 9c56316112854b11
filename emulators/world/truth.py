"""World truth for judging: what really is where, straight from pybullet, for tools only.

An experiment judges a controller on what the world knows and the controller cannot: where a
surface lies under a fingertip (paper 000's state, paper-reproductions.md §1.2 E), where a wire's
centreline runs (paper 002), what touches which link, where each object is. Control never imports
this module (the ``control-io`` import contract forbids every `graspio.emulators` module, and
tests/test_import_contracts.py shows it bites for this one): a controller that could read the
truth would be judged on itself.

Every query reads the world as it is now (contacts: after the last physics step) and changes
nothing. Frames are the world's (the table top at z = 0), lengths in m unless a name says mm.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from graspio.emulators.world import bh8280_geometry as bh
from graspio.emulators.world import hande_parts
from graspio.emulators.world.build import BuiltWorld
from graspio.emulators.world.engine import GROUP_OBJECT, GROUP_STATIC
from graspio.emulators.world.hands import HandModel
from graspio.emulators.world.scene import SceneError

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

SURFACE_RANGE_MM = 100.0
"""How far along a fingertip's normal `surface_pose` looks (the proximity rays' default reach)."""
_SEEN_BY_SENSORS = GROUP_OBJECT | GROUP_STATIC


@dataclass(frozen=True, slots=True)
class SurfacePose:
    """The surface under a fingertip in paper 000's state (d, x_rot, z_rot): ``distance_mm``
    along the outward normal u from the sensor centroid c to the surface, and the two angles of
    the surface's normal n in the sensor frame S, x_rot = atan2(n_y, -n_z) and
    z_rot = atan2(n_y, n_x) (deg; 90 and 90 when the surface is parallel to the face).
    ``point_m`` (where u meets the surface) and ``normal`` (unit, back toward the finger) are in
    the world; ``body`` is the surface's name in the world."""

    distance_mm: float
    x_rot_deg: float
    z_rot_deg: float
    body: str
    point_m: Vec3
    normal: Vec3


@dataclass(frozen=True, slots=True)
class Contact:
    """One contact point on a link: the ``body`` touching it (its world name) and that body's
    ``link`` (-1 its base), the ``normal_force_n``, the point on the link (``position_m``) and
    the unit ``normal`` pointing from the other body toward the link, both in the world."""

    body: str
    link: int
    normal_force_n: float
    position_m: Vec3
    normal: Vec3


@dataclass(frozen=True, slots=True)
class ObjectPose:
    """An object's frame in the world: ``position_m`` and its rotation, as a quaternion
    (x, y, z, w) and as roll, pitch, yaw (rad, extrinsic x-y-z)."""

    position_m: Vec3
    quaternion_xyzw: Quat
    rpy_rad: Vec3


def _vec(values: Sequence[float]) -> Vec3:
    return float(values[0]), float(values[1]), float(values[2])


def _hand(built: BuiltWorld, model: str | None = None) -> HandModel:
    hand = built.hand
    if hand is None:
        raise SceneError(f"scene {built.scene.name!r} has no hand")
    if model is not None and hand.name != model:
        raise SceneError(f"scene {built.scene.name!r} has a {hand.name}, not a {model}")
    return hand


def body_name(built: BuiltWorld, body_id: int) -> str:
    """The world's name of body ``body_id`` (the hand's model name for the hand)."""
    if built.hand is not None and body_id == built.hand.body:
        return built.hand.name
    for name, uid in built.world.names.items():
        if uid == body_id:
            return name
    return f"body{body_id}"


# -- the hand's links ---------------------------------------------------------------------------


def hand_link_names(built: BuiltWorld) -> dict[int, str]:
    """The hand's link indices (-1 its base) by the names of the control side's kinematic
    models (`graspio.drivers.interfaces.kinematics_*`)."""
    hand = _hand(built)
    names = {-1: "base"}
    if hand.name == "bh8-280":
        for f in bh.FINGERS:
            names |= {
                bh.knuckle_link(f): f"F{f}.knuckle",
                bh.inner_link(f): f"F{f}.inner",
                bh.distal_link(f): f"F{f}.distal",
            }
    elif hand.name == "hand-e":
        for links in hande_parts.LINKS.values():
            names |= {
                links.finger: f"{links.name}.finger",
                links.pad: f"{links.name}.pad",
                links.nail: f"{links.name}.nail",
            }
    else:  # the 2F-85: its two fingers are its only links
        names |= {0: "left.finger", 1: "right.finger"}
    return names


def hand_link_poses(built: BuiltWorld) -> dict[str, tuple[Vec3, Quat]]:
    """Every hand link's frame in the world now (position m, quaternion x y z w), by name; the
    base is its link frame (pybullet reports a base at its centre of mass)."""
    hand = _hand(built)
    p = built.world.p
    poses: dict[str, tuple[Vec3, Quat]] = {}
    for link, name in hand_link_names(built).items():
        if link < 0:
            com, orn = p.getBasePositionAndOrientation(hand.body)
            info = p.getDynamicsInfo(hand.body, -1)
            inv_pos, inv_orn = p.invertTransform(info[3], info[4])
            pos, orn = p.multiplyTransforms(com, orn, inv_pos, inv_orn)
        else:
            state = p.getLinkState(hand.body, link, computeForwardKinematics=1)
            pos, orn = state[4], state[5]
        poses[name] = (_vec(pos), (float(orn[0]), float(orn[1]), float(orn[2]), float(orn[3])))
    return poses


# -- paper 000: the surface under a fingertip -------------------------------------------------


def triangle_frame(built: BuiltWorld, finger: int) -> tuple[np.ndarray, np.ndarray]:
    """BH8-280 finger 1..3's sensor frame S in the world now: (origin c, the centroid of
    sensors 1-3, m; rotation S -> world, the distal link's axes)."""
    hand = _hand(built, "bh8-280")
    if finger not in bh.FINGERS:
        raise ValueError(f"finger must be one of {bh.FINGERS}, got {finger!r}")
    p = built.world.p
    state = p.getLinkState(hand.body, bh.distal_link(finger), computeForwardKinematics=1)
    rotation = np.asarray(p.getMatrixFromQuaternion(state[5]), dtype=np.float64).reshape(3, 3)
    centroid = np.mean(np.asarray(bh.SENSOR_ORIGINS_M[:3], dtype=np.float64), axis=0)
    return np.asarray(state[4], dtype=np.float64) + rotation @ centroid, rotation


def surface_pose(
    built: BuiltWorld, finger: int, *, max_range_mm: float = SURFACE_RANGE_MM
) -> SurfacePose | None:
    """The surface that BH8-280 finger 1..3 faces, as paper 000's state (`SurfacePose`), or None
    when nothing the sensors can see (objects, the table) lies within ``max_range_mm`` along
    the face's outward normal. The surface is taken as locally planar where u meets it (the
    paper's assumption, P §III-C), so d is the distance to that point."""
    origin, rotation = triangle_frame(built, finger)
    outward = -rotation[:, 1]
    reach = max_range_mm / 1000.0
    end = origin + reach * outward
    hit = built.world.p.rayTestBatch(
        [origin.tolist()], [end.tolist()], collisionFilterMask=_SEEN_BY_SENSORS
    )[0]
    uid, _, fraction, point, normal = hit
    if uid < 0:
        return None
    n = rotation.T @ np.asarray(normal, dtype=np.float64)
    return SurfacePose(
        distance_mm=float(fraction) * max_range_mm,
        x_rot_deg=math.degrees(math.atan2(n[1], -n[2])),
        z_rot_deg=math.degrees(math.atan2(n[1], n[0])),
        body=body_name(built, int(uid)),
        point_m=_vec(point),
        normal=_vec(normal),
    )


# -- paper 002: wires ---------------------------------------------------------------------------


def wire_centreline(built: BuiltWorld, name: str) -> tuple[Vec3, ...]:
    """Wire ``name``'s true centreline now: the centres of its capsules, first end first, in
    the world (m); consecutive points are one segment length apart while the chain holds."""
    try:
        segments = built.wires[name]
    except KeyError:
        known = ", ".join(sorted(built.wires)) or "none"
        raise KeyError(f"no wire named {name!r} in the world (known: {known})") from None
    p = built.world.p
    return tuple(_vec(p.getBasePositionAndOrientation(body)[0]) for body in segments)


# -- contacts and poses -------------------------------------------------------------------------


def contacts(built: BuiltWorld, body: str | None = None) -> Mapping[str, tuple[Contact, ...]]:
    """The contact points (after the last physics step) on each link of ``body`` (a world
    name; the hand when None), by link name (the hand's as `hand_link_names`, other bodies'
    ``"base"`` and ``"link<i>"``), with every other body; links touching nothing are left out."""
    p = built.world.p
    if body is None:
        uid, names = _hand(built).body, hand_link_names(built)
    else:
        uid, names = built.world.body(body), {}
    out: dict[str, list[Contact]] = {}
    for c in p.getContactPoints(bodyA=uid):
        if int(c[2]) == uid:
            continue
        link = int(c[3])
        key = names.get(link, "base" if link < 0 else f"link{link}")
        out.setdefault(key, []).append(
            Contact(
                body=body_name(built, int(c[2])),
                link=int(c[4]),
                normal_force_n=float(c[9]),
                position_m=_vec(c[5]),
                normal=_vec(c[7]),
            )
        )
    return {key: tuple(points) for key, points in out.items()}


def object_pose(built: BuiltWorld, name: str) -> ObjectPose:
    """Object (or any registered body) ``name``'s frame in the world now."""
    p = built.world.p
    position, orn = p.getBasePositionAndOrientation(built.world.body(name))
    q = (float(orn[0]), float(orn[1]), float(orn[2]), float(orn[3]))
    return ObjectPose(_vec(position), q, _vec(p.getEulerFromQuaternion(orn)))


def object_poses(built: BuiltWorld) -> dict[str, ObjectPose]:
    """Every scene object's pose, by name."""
    return {name: object_pose(built, name) for name in built.objects}
