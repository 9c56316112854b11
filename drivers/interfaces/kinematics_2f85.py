"""The Robotiq 2F-85 with paper 003's 11 x 11 tactile pads, for control code: the fingers and the
pads from the jaw opening.

Numbers (mm): an 85 mm stroke, the two fingers moving symmetrically (specs/reference/
sim-pybullet.md §1.2; the real fingertips rise a few mm on their four-bar linkage as they close
[S19], which graspio's parallel model leaves out, so the pads stay at one height); paper 003's pads
(003_13855e38aa0055aa.txt §II): 11 x 11 taxels at 2 mm pitch, a 22 x 22 mm sensing area on a
24 x 24 mm pad; the pads' centres 70 mm from the palm face.

Frames: the tool frame is the midpoint between the pad centres, +z from the palm toward the
fingertips, +x from the left pad (pad 0) to the right pad (pad 1) (`arm`'s gripper tool frame).
Each finger's link frame sits at its pad's centre on the face, with the tool frame's axes. Pad
frames (`kinematics`): +z toward the other pad, +y toward the fingertip, so the left pad's +x is
the tool's +y and the right pad's is the tool's -y. Taxel rows run along -y (row 0 at the
fingertip) and columns along the tool's +y (column 0 at the gripper's front, -y) on both pads
(framed-sensor-streams.md §4): the taxel in row r, column c is at pad y = (5 - r) 2 mm and pad
x = (c - 5) 2 mm on the left pad, -(c - 5) 2 mm on the right.
"""

from __future__ import annotations

from collections.abc import Mapping

from graspio.drivers.interfaces.kinematics import Frame3, JawOpening

STROKE_M = 0.085
PALM_TO_PADS_M = 0.070
TAXEL_ROWS = TAXEL_COLS = 11
TAXEL_PITCH_M = 0.002
FINGER_NAMES = ("left", "right")

_LEFT_FACE = Frame3.from_axes((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0))
_RIGHT_FACE = Frame3.from_axes((0.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0))


class Robotiq2F85Kinematics:
    """The 2F-85's `HandKinematics` over `JawOpening`. Names: links ``"base"`` (the tool frame:
    the gripper's body is built around it), ``"left.finger"``, ``"right.finger"``; no ranging
    sensors; pads ``"left.pad"`` (pad 0) and ``"right.pad"`` (pad 1)."""

    def link_frames(self, joints: JawOpening) -> Mapping[str, Frame3]:
        half = min(joints.opening_mm / 2000.0, STROKE_M / 2)
        return {
            "base": Frame3(),
            "left.finger": Frame3.translation((-half, 0.0, 0.0)),
            "right.finger": Frame3.translation((half, 0.0, 0.0)),
        }

    def sensor_frames(self, joints: JawOpening) -> Mapping[str, Frame3]:
        return {}

    def pad_frames(self, joints: JawOpening) -> Mapping[str, Frame3]:
        links = self.link_frames(joints)
        return {
            "left.pad": links["left.finger"] @ _LEFT_FACE,
            "right.pad": links["right.finger"] @ _RIGHT_FACE,
        }
