"""The Barrett BH8-280's forward kinematics for control code: links, paper 000's fingertip
proximity sensors and the tactile pads, from the joint angles a `Hand` reports.

Numbers (mm; specs/reference/sim-pybullet.md §1.1, whose sources are cited as [Sn] there):
- spread pivots of F1 and F2 at x = -/+25 mm (Aw, [S12]; Robotnik URDF [S9]) and z = 41.5 mm
  above the wrist flange ([S9]); F1 turns about +z and F2 about -z by the same spread angle, F3's
  knuckle is fixed and turned 180 deg about z, so F3 reaches toward -y ([S2]: r = [-1, 1, 0]);
- the inner joint 50 mm out (A1, [S12]) and 33.9 mm up ([S9], [S10]) from the knuckle, about the
  finger's x axis; the inner link 70 mm (A2, [S12]; 69.94 in [S9], [S10]);
- the distal joint at the inner link's end, about x, with a fixed 42 deg bend toward the palm
  at zero (the Aalto layer's phi3 [S12]; GraspIt's outer offset is 40 deg, JHU's 45 [S10], [S11]);
  the distal link 50 mm (A3, [S12]) with its closing face 9.5 mm from its axis (D3, [S12]);
- the palm surface, the hand's tool frame, 80 mm above the flange ([S10]'s palm surface frame).

Paper 000's sensors (000_dd894981412eeeb2.txt §II, Fig. 3c: "three sensors arranged in a
triangle on the face of the finger ... with a fourth sensor at a 45° angle to the finger tip"),
placed as graspio's world places them (paper-reproductions.md §1.2 E; the paper gives no
dimensions): 1 and 2 at 26 mm along the distal link, 5 mm either side of its middle, 3 at 36 mm in
the middle, all on the face and looking out of it; 4 on the rounded tip (a cylinder of r 9.5 mm
about x at 40.5 mm along the link), where its surface faces 45 deg from the face normal toward the
tip. Each finger pad (the BH8-280's tactile option, [S5]) is 8 x 3 cells of 5 x 5.2 mm from 10 to
50 mm along the distal face (the world's layout; Barrett does not publish one); the palm pad's
24 cells lie on the palm surface in rows of 5, 7, 7, 5.

Frames (see `kinematics`): each finger's links have x along their joint axes, -y toward the
closing side (the face), z along the link. Finger pad frames: centre of the pad on the face;
rows along +y (row 0 nearest the distal joint, 5 mm pitch), columns along +x (column 0 at -x,
5.2 mm pitch). The palm pad frame is the tool frame: rows along +y (row 0 toward F3), 10.6 mm
pitch; columns along +x, 11 mm pitch.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from graspio.drivers.interfaces.hand import HandState
from graspio.drivers.interfaces.kinematics import Frame3, Vector3

SPREAD_PIVOT_X_M = 0.025
SPREAD_PIVOT_Z_M = 0.0415
KNUCKLE_OUT_M = 0.050
KNUCKLE_RISE_M = 0.0339
INNER_LINK_M = 0.070
DISTAL_LINK_M = 0.050
FACE_OFFSET_M = 0.0095
DISTAL_BEND_RAD = math.radians(42.0)
PALM_Z_M = 0.080
"""The palm surface (the tool frame) above the wrist flange (the base frame)."""

TIP_AXIS_M = DISTAL_LINK_M - FACE_OFFSET_M
"""Where the rounded tip's axis crosses the distal link: its face runs straight to here."""
_S45 = math.sqrt(0.5)
PROXIMITY_SENSORS: tuple[tuple[Vector3, Vector3], ...] = (
    ((-0.005, -FACE_OFFSET_M, 0.026), (0.0, -1.0, 0.0)),
    ((0.005, -FACE_OFFSET_M, 0.026), (0.0, -1.0, 0.0)),
    ((0.0, -FACE_OFFSET_M, 0.036), (0.0, -1.0, 0.0)),
    ((0.0, -FACE_OFFSET_M * _S45, TIP_AXIS_M + FACE_OFFSET_M * _S45), (0.0, -_S45, _S45)),
)
"""(window, unit optical axis) of sensors 1..4 in the distal link's frame (m)."""
TRIANGLE_CENTRE_M: Vector3 = (
    sum(s[0][0] for s in PROXIMITY_SENSORS[:3]) / 3,
    -FACE_OFFSET_M,
    sum(s[0][2] for s in PROXIMITY_SENSORS[:3]) / 3,
)
"""Paper 000's sensor frame origin c: the centroid of sensors 1-3, (0, -9.5, 29.33) mm."""

PAD_ROWS, PAD_COLS = 8, 3
PAD_ROW_M, PAD_COL_M = 0.005, 0.0052
PAD_START_M = 0.010
PAD_CENTRE_M: Vector3 = (0.0, -FACE_OFFSET_M, PAD_START_M + PAD_ROWS * PAD_ROW_M / 2)
PALM_ROWS = (5, 7, 7, 5)
PALM_ROW_M, PALM_COL_M = 0.0106, 0.011

FINGER_NAMES = ("F1", "F2", "F3")
_ACROSS = (1.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class BH8280Joints:
    """Joint angles (rad): per finger F1..F3 the inner link from the palm and the outer link
    relative to the inner (without the fixed 42 deg bend), and the spread of F1 and F2."""

    inner_rad: tuple[float, float, float]
    outer_rad: tuple[float, float, float]
    spread_rad: float = 0.0

    def __post_init__(self) -> None:
        values = (*self.inner_rad, *self.outer_rad, self.spread_rad)
        if len(self.inner_rad) != 3 or len(self.outer_rad) != 3:
            raise ValueError("BH8280Joints needs three inner and three outer angles")
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"BH8280Joints needs finite angles, got {self!r}")

    @staticmethod
    def coupled(inner_rad: tuple[float, float, float], spread_rad: float = 0.0) -> BH8280Joints:
        """Fingers with their TorqueSwitches engaged: outer = inner / 3 ([S11]; [S1]'s gears)."""
        outer = (inner_rad[0] / 3, inner_rad[1] / 3, inner_rad[2] / 3)
        return BH8280Joints(inner_rad, outer, spread_rad)

    @staticmethod
    def from_hand_state(state: HandState) -> BH8280Joints:
        """The angles of one `Hand.update()` snapshot (the inner-link encoders where fitted)."""
        f1, f2, f3 = state.fingers
        return BH8280Joints(
            (f1.inner_link_rad, f2.inner_link_rad, f3.inner_link_rad),
            (f1.outer_link_rad, f2.outer_link_rad, f3.outer_link_rad),
            state.spread.position_rad,
        )


_BASE_IN_TOOL = Frame3.translation((0.0, 0.0, -PALM_Z_M))


def _knuckle_in_base(finger: int, spread_rad: float) -> Frame3:
    if finger == 3:
        return Frame3.about_z(math.pi, (0.0, 0.0, SPREAD_PIVOT_Z_M))
    x = -SPREAD_PIVOT_X_M if finger == 1 else SPREAD_PIVOT_X_M
    angle = spread_rad if finger == 1 else -spread_rad
    return Frame3.about_z(angle, (x, 0.0, SPREAD_PIVOT_Z_M))


class BH8280Kinematics:
    """The BH8-280's `HandKinematics` over `BH8280Joints`. Names: links ``"base"`` (the wrist
    flange) and ``"F1.knuckle"``, ``"F1.inner"``, ``"F1.distal"`` ... ``"F3.distal"``; sensors
    ``"F1.prox1"`` .. ``"F3.prox4"``; pads ``"F1.pad"`` .. ``"F3.pad"`` and ``"palm.pad"``."""

    def link_frames(self, joints: BH8280Joints) -> Mapping[str, Frame3]:
        frames = {"base": _BASE_IN_TOOL}
        for finger, name in enumerate(FINGER_NAMES, start=1):
            knuckle = _BASE_IN_TOOL @ _knuckle_in_base(finger, joints.spread_rad)
            inner = knuckle @ Frame3.about_x(
                joints.inner_rad[finger - 1], (0.0, KNUCKLE_OUT_M, KNUCKLE_RISE_M)
            )
            distal = inner @ Frame3.about_x(
                DISTAL_BEND_RAD + joints.outer_rad[finger - 1], (0.0, 0.0, INNER_LINK_M)
            )
            frames |= {f"{name}.knuckle": knuckle, f"{name}.inner": inner, f"{name}.distal": distal}
        return frames

    def distal_frames(self, joints: BH8280Joints) -> dict[str, Frame3]:
        links = self.link_frames(joints)
        return {name: links[f"{name}.distal"] for name in FINGER_NAMES}

    def sensor_frames(self, joints: BH8280Joints) -> Mapping[str, Frame3]:
        frames: dict[str, Frame3] = {}
        for name, distal in self.distal_frames(joints).items():
            for i, (window, axis) in enumerate(PROXIMITY_SENSORS, start=1):
                frames[f"{name}.prox{i}"] = distal @ Frame3.looking_along(window, axis, _ACROSS)
        return frames

    def triangle_frames(self, joints: BH8280Joints) -> Mapping[str, Frame3]:
        """Paper 000's sensor frame S of each finger (paper-reproductions.md §1.2 E): origin at
        the centroid c of sensors 1-3, the distal link's axes, so the outward normal is -y."""
        centre = Frame3.translation(TRIANGLE_CENTRE_M)
        return {name: distal @ centre for name, distal in self.distal_frames(joints).items()}

    def pad_frames(self, joints: BH8280Joints) -> Mapping[str, Frame3]:
        # On the face, out of it (-y), rows toward the tip (+z): x = y cross z stays the link's x.
        on_face = Frame3.from_axes(PAD_CENTRE_M, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))
        frames = {f"{name}.pad": d @ on_face for name, d in self.distal_frames(joints).items()}
        frames["palm.pad"] = Frame3()
        return frames


def plane_state(
    frame: Frame3, point_m: Vector3, normal: Vector3
) -> tuple[float, float, float] | None:
    """Paper 000's state s = (d mm, x_rot deg, z_rot deg) of the plane through ``point_m`` with
    unit ``normal`` (both in ``frame``'s parent; the normal pointing back toward the finger),
    seen from sensor frame ``frame`` (`triangle_frames`): d along the outward normal u = -y to
    the plane, x_rot = atan2(n_y, -n_z), z_rot = atan2(n_y, n_x) (paper-reproductions.md §1.2 E;
    both 90 when the plane is parallel to the face). None when the plane does not cross u ahead
    of the face or faces away."""
    inverse = frame.inverse()
    nx, ny, nz = inverse.rotate(normal)
    px, py, pz = inverse.transform_point(point_m)
    if ny <= 0:
        return None
    # In S the ray from c is t (0, -1, 0): it meets n . (q - p) = 0 at t = n . p / -n_y.
    distance = (nx * px + ny * py + nz * pz) / -ny
    if distance <= 0:
        return None
    return 1000.0 * distance, math.degrees(math.atan2(ny, -nz)), math.degrees(math.atan2(ny, nx))
