"""The Robotiq Hand-E with paper 002's REMODEL fingers, for control code: fingers, the 5 x 5
tactile pads and the four VL6180X ToF sensors of each finger, from the jaw opening.

Numbers (mm; specs/reference/sim-pybullet.md §1.3 and paper 002, 002_09ffa80f3ffeb86b.txt):
- two prismatic fingers, 0..25 mm each, a 50 mm stroke, moving symmetrically; the finger joints
  99 mm above the base's mounting face (ros-industrial Hand-E xacro [S22]); the base frame is the
  centre of graspio's 99 mm tall base box, so the joints are 49.5 mm above it;
- the tool frame is the fingertips' midpoint on the tips' plane, 50 mm along the fingers from
  their joints (graspio's REMODEL finger), i.e. 99.5 mm above the base frame; +z along the
  approach, +y toward the left finger (the Hand-E's own tool frame, not `arm`'s gripper default);
- REMODEL finger (P §II-A): a 5 x 5 taxel pad at 3.55 mm pitch on the inner face, its centre
  36 mm along the finger (14 mm above the tips), row 0 nearest the tip; the fingernail 48 mm along;
- the ToF housing on the rear side (P §II-A, "up to 4 VL6180X"), placed as graspio's world places
  them (paper-reproductions.md §2.5): CE0 at (0, 12, 47) mm looking down the finger (3 mm behind
  the tips), CE1 at (0, 16, 36) out of the rear face, CE2 and CE3 at (+-11, 12, 36) to the sides.

Finger frames: the origin on the pad face's plane (y = 0) at the joint, x across the finger,
+y out of the finger's back (away from the other finger), z toward the tip. The right finger is the
same part turned 180 deg about the approach axis. A finger's position q is its pad face's distance
from the centre plane: q = opening / 2. Pad frames (`kinematics`): +z toward the other finger,
+y toward the tip; the taxel in row r, column c sits at x = (c - 2) 3.55 mm, y = (2 - r) 3.55 mm.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from graspio.drivers.interfaces.kinematics import Frame3, JawOpening, Vector3

STROKE_M = 0.025
"""One finger's travel; the opening is 0..50 mm."""
JOINT_Z_M = 0.099 - 0.0495
"""The finger joints above the base frame (99 mm above the mounting face, [S22])."""
TIP_Z_M = 0.050
PAD_Z_M = 0.036
NAIL_Z_M = 0.048
TOOL_Z_M = JOINT_Z_M + TIP_Z_M
TAXEL_ROWS = TAXEL_COLS = 5
TAXEL_PITCH_M = 0.00355
TOF_SENSORS: tuple[tuple[Vector3, Vector3], ...] = (
    ((0.0, 0.012, 0.047), (0.0, 0.0, 1.0)),
    ((0.0, 0.016, 0.036), (0.0, 1.0, 0.0)),
    ((0.011, 0.012, 0.036), (1.0, 0.0, 0.0)),
    ((-0.011, 0.012, 0.036), (-1.0, 0.0, 0.0)),
)
"""(window, unit optical axis) of CE0..CE3 in the finger's frame (m)."""
FINGER_NAMES = ("left", "right")

_BASE_IN_TOOL = Frame3.translation((0.0, 0.0, -TOOL_Z_M))
_ON_FACE = Frame3.from_axes((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))


def taxel_offsets_m() -> tuple[Vector3, ...]:
    """The 25 taxel centres in a pad frame, row-major, row 0 nearest the tip."""
    half = (TAXEL_ROWS - 1) / 2
    return tuple(
        ((c - half) * TAXEL_PITCH_M, (half - r) * TAXEL_PITCH_M, 0.0)
        for r in range(TAXEL_ROWS)
        for c in range(TAXEL_COLS)
    )


class HandEKinematics:
    """The Hand-E's `HandKinematics` over `JawOpening`. Names: links ``"base"``,
    ``"left.finger"``, ``"left.pad"``, ``"left.nail"`` and the same for ``"right"``; sensors
    ``"left.tof0"`` .. ``"right.tof3"`` (by CE index); pads ``"left.pad"``, ``"right.pad"``."""

    def finger_frames(self, joints: JawOpening) -> dict[str, Frame3]:
        q = min(joints.opening_mm / 2000.0, STROKE_M)
        return {
            "left": _BASE_IN_TOOL @ Frame3.translation((0.0, q, JOINT_Z_M)),
            "right": _BASE_IN_TOOL @ Frame3.about_z(math.pi, (0.0, -q, JOINT_Z_M)),
        }

    def link_frames(self, joints: JawOpening) -> Mapping[str, Frame3]:
        frames = {"base": _BASE_IN_TOOL}
        for name, finger in self.finger_frames(joints).items():
            frames[f"{name}.finger"] = finger
            frames[f"{name}.pad"] = finger @ Frame3.translation((0.0, 0.0, PAD_Z_M))
            frames[f"{name}.nail"] = finger @ Frame3.translation((0.0, 0.0, NAIL_Z_M))
        return frames

    def sensor_frames(self, joints: JawOpening) -> Mapping[str, Frame3]:
        frames: dict[str, Frame3] = {}
        for name, finger in self.finger_frames(joints).items():
            for ce, (window, axis) in enumerate(TOF_SENSORS):
                # +x across the finger; CE2 and CE3 look across it, so theirs is toward the tip.
                across = (0.0, 0.0, 1.0) if abs(axis[0]) > 0.5 else (1.0, 0.0, 0.0)
                frames[f"{name}.tof{ce}"] = finger @ Frame3.looking_along(window, axis, across)
        return frames

    def pad_frames(self, joints: JawOpening) -> Mapping[str, Frame3]:
        at_pad = Frame3.translation((0.0, 0.0, PAD_Z_M)) @ _ON_FACE
        return {f"{name}.pad": f @ at_pad for name, f in self.finger_frames(joints).items()}
