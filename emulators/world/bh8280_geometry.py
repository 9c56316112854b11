"""The BH8-280's geometry: our own primitive model from published numbers (sim-pybullet.md
§1.1), its joint limits, and where its pads' cells and proximity sensors sit.

Geometry (lengths in m in code, mm in prose). The base frame's origin is the wrist flange (where
the F/T sensor sits), +z out of the palm. The base is a cylinder r 45 x 68 mm under a palm plate
76 x 46 x 12 mm whose top (z = 80 mm) is the palm surface and the tool frame. Per finger: a
knuckle (F1/F2 spread about z at x = -/+25 mm, z = 41.5 mm, F1 turning about +z and F2 about -z
so both read the same spread angle; F3's knuckle is fixed), the inner joint 50 mm out and
33.9 mm up from the spread pivot (z = 75.4 mm; F3 at y = -50 mm), an inner link of 70 mm and a
distal link of 50 mm whose closing face lies 9.5 mm from its axis (boxes 23 mm wide, 19 mm
thick; the distal link's tip is rounded, a cylinder of r 9.5 mm across it). At zero the fingers
point straight out of the palm and the distal link carries a fixed 42 deg bend toward the palm
(OWD's outer-joint offset): the open hand is a claw whose fingertips come within 10-24 mm of its
axis, their faces looking inward and back toward the palm. Joints: spread 0..180 deg, inner
0..140 deg, outer 0..48 deg relative to the inner link. Masses are JHU's (palm 0.506, knuckle
0.141, inner 0.062, distal 0.041 kg: 1.238 kg in all); inertias pybullet derives from the shapes.

Each finger's local frame: x along its joint axes, -y the closing side (the pads), z along the
link. The distal link's 8 x 3 tactile pad covers 10..50 mm along the link (to the tip) and
+-7.8 mm across (cells 5 x 5.2 mm; a contact up to 4 mm beyond, on the finger's edges, loads the
nearest cell); cell i is row i // 3 (row 0 nearest the distal joint), column i % 3 (column 0 at
-x). The palm pad's 24 cells lie on the palm surface in rows of 5, 7, 7, 5 (row 0 toward F3,
-y; pitch 11 mm across x, 10.6 mm between rows; cell area 0.97 cm^2, RCPRG's 10 x 9.7 mm).
Paper 000's proximity sensors sit on the distal face: 1 and 2 at 26 mm along the link, 5 mm
either side of its middle, 3 at 36 mm in the middle (the triangle), 4 on the rounded tip where
its surface is tilted 45 deg from the face normal toward the tip (47.2 mm along, 6.7 mm out).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from graspio.emulators.world.engine import GROUP_ALL, GROUP_HAND, World

# -- numbers (m, kg, rad) -------------------------------------------------------------------------
SPREAD_PIVOT_X_M = 0.025  # Aw
SPREAD_PIVOT_Z_M = 0.0415
KNUCKLE_M = 0.050  # A1: spread axis to inner joint
KNUCKLE_RISE_M = 0.0339
INNER_M = 0.070  # A2
DISTAL_M = 0.050  # A3
TIP_OFFSET_M = 0.0095  # D3: the closing face from the distal link's axis
FINGER_WIDTH_M = 0.023
LINK_THICKNESS_M = 2 * TIP_OFFSET_M
DISTAL_BEND_RAD = math.radians(42.0)
PALM_Z_M = 0.080
BASE_RADIUS_M = 0.045
BASE_HEIGHT_M = 0.068
PALM_PLATE_M = (0.076, 0.046, 0.012)
BASE_COM_Z_M = 0.045
"""The base's centre of mass above the flange: pybullet reports the base's pose there."""

SPREAD_MAX_RAD = math.pi
INNER_MAX_RAD = math.radians(140.0)
OUTER_MAX_RAD = math.radians(48.0)

PALM_KG = 0.506
KNUCKLE_KG = 0.141
INNER_KG = 0.062
DISTAL_KG = 0.041
HAND_KG = PALM_KG + 3 * (KNUCKLE_KG + INNER_KG + DISTAL_KG)

FINGERS = (1, 2, 3)
LINKS_PER_FINGER = 3
"""Link indices: finger f's knuckle 3(f-1), inner link 3(f-1)+1, distal link 3(f-1)+2."""

# -- sensors on the distal link (finger frame: x across, -y the face, z along the link) ------------
PAD_ROWS = 8
PAD_COLS = 3
PAD_START_M = 0.010
PAD_ROW_M = 0.005
PAD_COL_M = 0.0052
PAD_MARGIN_M = 0.004
"""A contact this close outside a pad's cells (its rounded edge, the tip) loads the nearest cell."""
PAD_CELL_CM2 = PAD_ROW_M * PAD_COL_M * 1e4
PALM_ROWS = (5, 7, 7, 5)
PALM_COL_M = 0.011
PALM_ROW_M = 0.0106
PALM_CELL_CM2 = 0.97

TIP_CENTRE_M = DISTAL_M - TIP_OFFSET_M
"""The rounded tip's axis (along x) on the distal link: the face runs straight to here."""
_S45 = math.sqrt(0.5)
SENSOR_ORIGINS_M = (
    (-0.005, -TIP_OFFSET_M, 0.026),
    (0.005, -TIP_OFFSET_M, 0.026),
    (0.0, -TIP_OFFSET_M, 0.036),
    (0.0, -TIP_OFFSET_M * _S45, TIP_CENTRE_M + TIP_OFFSET_M * _S45),
)
SENSOR_AXES = ((0.0, -1.0, 0.0), (0.0, -1.0, 0.0), (0.0, -1.0, 0.0), (0.0, -_S45, _S45))
"""Unit optical axes in the distal frame: 1-3 along the face normal, 4 tilted 45 deg to the tip
(it sits on the rounded tip, where the surface faces that way)."""


def knuckle_link(finger: int) -> int:
    return LINKS_PER_FINGER * (finger - 1)


def inner_link(finger: int) -> int:
    return LINKS_PER_FINGER * (finger - 1) + 1


def distal_link(finger: int) -> int:
    return LINKS_PER_FINGER * (finger - 1) + 2


@dataclass(frozen=True, slots=True)
class JointLimits:
    lower_rad: float
    upper_rad: float


JOINT_LIMITS: dict[str, JointLimits] = {
    "spread": JointLimits(0.0, SPREAD_MAX_RAD),
    "inner": JointLimits(0.0, INNER_MAX_RAD),
    "outer": JointLimits(0.0, OUTER_MAX_RAD),
}


def finger_pad_cell(x_m: float, z_m: float) -> int | None:
    """The finger-pad cell (0..23) under distal-frame point (x across, z along), or None."""
    half_width = PAD_COLS * PAD_COL_M / 2
    end = PAD_START_M + PAD_ROWS * PAD_ROW_M
    if not (
        PAD_START_M - PAD_MARGIN_M <= z_m <= end + PAD_MARGIN_M
        and abs(x_m) <= half_width + PAD_MARGIN_M
    ):
        return None
    row = min(max(math.floor((z_m - PAD_START_M) / PAD_ROW_M), 0), PAD_ROWS - 1)
    col = min(max(math.floor((x_m + half_width) / PAD_COL_M), 0), PAD_COLS - 1)
    return row * PAD_COLS + col


def palm_pad_cell(x_m: float, y_m: float) -> int | None:
    """The palm-pad cell (0..23) under base-frame point (x, y) on the palm surface, or None."""
    row = math.floor(y_m / PALM_ROW_M + len(PALM_ROWS) / 2)
    if not 0 <= row < len(PALM_ROWS):
        return None
    n = PALM_ROWS[row]
    col = math.floor(x_m / PALM_COL_M + n / 2)
    if not 0 <= col < n:
        return None
    return sum(PALM_ROWS[:row]) + col


# -- building -------------------------------------------------------------------------------------

_Part = tuple[int, Sequence[float], Sequence[float], Sequence[float]]
"""(pybullet geometry, dims (box half extents, or (radius, length)), position, quaternion)."""


def _shape(world: World, parts: Sequence[_Part], rgba: Sequence[float]) -> tuple[int, int]:
    p = world.p
    kinds = [k for k, _, _, _ in parts]
    half = [list(d) if k == p.GEOM_BOX else [0, 0, 0] for k, d, _, _ in parts]
    radii = [0.0 if k == p.GEOM_BOX else d[0] for k, d, _, _ in parts]
    lengths = [0.0 if k == p.GEOM_BOX else d[1] for k, d, _, _ in parts]
    positions = [list(pos) for _, _, pos, _ in parts]
    orientations = [list(q) for _, _, _, q in parts]
    collision = p.createCollisionShapeArray(
        shapeTypes=kinds,
        halfExtents=half,
        radii=radii,
        lengths=lengths,
        collisionFramePositions=positions,
        collisionFrameOrientations=orientations,
    )
    visual = p.createVisualShapeArray(
        shapeTypes=kinds,
        halfExtents=half,
        radii=radii,
        lengths=lengths,
        rgbaColors=[list(rgba)] * len(parts),
        visualFramePositions=positions,
        visualFrameOrientations=orientations,
    )
    return int(collision), int(visual)


def _quat_x(angle: float) -> tuple[float, float, float, float]:
    return (math.sin(angle / 2), 0.0, 0.0, math.cos(angle / 2))


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2))


_IDENTITY = (0.0, 0.0, 0.0, 1.0)
_ALONG_X = (0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5))  # a cylinder's z turned onto x


def create_hand_body(
    world: World, position_m: Sequence[float], orientation: Sequence[float]
) -> int:
    """The BH8-280 multibody with its base frame at ``position_m``/``orientation`` (world)."""
    p = world.p
    dark, grey = (0.2, 0.2, 0.22, 1.0), (0.75, 0.75, 0.78, 1.0)
    px, py, pz = (v / 2 for v in PALM_PLATE_M)
    base = _shape(
        world,
        [
            (p.GEOM_CYLINDER, (BASE_RADIUS_M, BASE_HEIGHT_M), (0, 0, BASE_HEIGHT_M / 2), _IDENTITY),
            (p.GEOM_BOX, (px, py, pz), (0, 0, PALM_Z_M - pz), _IDENTITY),
        ],
        dark,
    )
    joint_at = (0.0, KNUCKLE_M, KNUCKLE_RISE_M)
    knuckle = _shape(world, [(p.GEOM_CYLINDER, (0.015, 0.024), joint_at, _ALONG_X)], dark)
    half_w, half_t = FINGER_WIDTH_M / 2, LINK_THICKNESS_M / 2
    inner = _shape(
        world, [(p.GEOM_BOX, (half_w, half_t, INNER_M / 2), (0, 0, INNER_M / 2), _IDENTITY)], grey
    )
    straight = DISTAL_M - TIP_OFFSET_M
    distal = _shape(
        world,
        [
            (p.GEOM_BOX, (half_w, half_t, straight / 2), (0, 0, straight / 2), _IDENTITY),
            (p.GEOM_CYLINDER, (TIP_OFFSET_M, FINGER_WIDTH_M), (0, 0, straight), _ALONG_X),
        ],
        grey,
    )
    masses, collisions, visuals, positions, orientations = [], [], [], [], []
    inertial, parents, types, axes = [], [], [], []
    for finger in FINGERS:
        k = knuckle_link(finger)
        if finger == 3:
            knuckle_pos, knuckle_orn, knuckle_type = (
                (0.0, 0.0, SPREAD_PIVOT_Z_M),
                _quat_z(math.pi),
                p.JOINT_FIXED,
            )
            spread_axis = (0.0, 0.0, 1.0)
        else:
            x = -SPREAD_PIVOT_X_M if finger == 1 else SPREAD_PIVOT_X_M
            knuckle_pos, knuckle_orn, knuckle_type = (
                (x, 0.0, SPREAD_PIVOT_Z_M),
                _IDENTITY,
                (p.JOINT_REVOLUTE),
            )
            spread_axis = (0.0, 0.0, 1.0 if finger == 1 else -1.0)
        masses += [KNUCKLE_KG, INNER_KG, DISTAL_KG]
        collisions += [knuckle[0], inner[0], distal[0]]
        visuals += [knuckle[1], inner[1], distal[1]]
        positions += [knuckle_pos, joint_at, (0.0, 0.0, INNER_M)]
        orientations += [knuckle_orn, _IDENTITY, _quat_x(DISTAL_BEND_RAD)]
        inertial += [(0.0, 0.6 * KNUCKLE_M, 0.8 * KNUCKLE_RISE_M), (0, 0, INNER_M / 2),
                     (0, 0, DISTAL_M / 2)]  # fmt: skip
        parents += [0, k + 1, k + 2]  # createMultiBody counts the base as 0
        types += [knuckle_type, p.JOINT_REVOLUTE, p.JOINT_REVOLUTE]
        axes += [spread_axis, (1.0, 0.0, 0.0), (1.0, 0.0, 0.0)]
    body = int(
        p.createMultiBody(
            baseMass=PALM_KG,
            baseCollisionShapeIndex=base[0],
            baseVisualShapeIndex=base[1],
            basePosition=list(position_m),
            baseOrientation=list(orientation),
            baseInertialFramePosition=[0.0, 0.0, BASE_COM_Z_M],
            linkMasses=masses,
            linkCollisionShapeIndices=collisions,
            linkVisualShapeIndices=visuals,
            linkPositions=positions,
            linkOrientations=orientations,
            linkInertialFramePositions=inertial,
            linkInertialFrameOrientations=[_IDENTITY] * len(masses),
            linkParentIndices=parents,
            linkJointTypes=types,
            linkJointAxis=axes,
        )
    )
    if body < 0:
        raise RuntimeError("pybullet could not create the BH8-280 body")
    for link in range(-1, len(masses)):
        p.setCollisionFilterGroupMask(body, link, GROUP_HAND, GROUP_ALL)
        p.changeDynamics(body, link, lateralFriction=0.8, spinningFriction=0.003, restitution=0.0)
    for finger in FINGERS:
        if finger != 3:
            _limit(world, body, knuckle_link(finger), JOINT_LIMITS["spread"])
        _limit(world, body, inner_link(finger), JOINT_LIMITS["inner"])
        _limit(world, body, distal_link(finger), JOINT_LIMITS["outer"])
    return body


def _limit(world: World, body: int, link: int, limits: JointLimits) -> None:
    world.p.changeDynamics(
        body, link, jointLowerLimit=limits.lower_rad, jointUpperLimit=limits.upper_rad
    )
