"""The re-grasp correction as one relative arm move in the tool frame (003_13855e38aa0055aa.txt
§III-B: "a relative motion of the robot is executed", one correction move).

Frames. The tool frame is arm.py's: +z from the palm toward the fingertips, +x along the closing
line from the left pad (0) to the right pad (1), +y = z x x. The pad frame is `correction`'s: +z
toward row 10 and +y toward column 10. Pad rows run from the fingertip (row 0) to the palm
(row 10), so pad +z is tool -z. Mounting convention of both pads: column 0 faces the gripper's
front, i.e. tool -y, so column 10 (pad +y) is tool +y.

Direction. The gripper moves BY the correction vector: moving toward the side the contact is on
brings the contact to the pads' centre. Contact only on rows 0-1 (the object barely between the
fingertips) gives a negative pad-z shift, so the move is toward the fingertips, tool +z, deeper
onto the object; contact only on columns 0-1 gives a negative pad-y shift, a move toward tool -y.
beta turns the gripper about tool +z, against the sign of l: with l > 0 the right pad (+x)
touches further toward column 10 (tool +y) than the left, so an object lying across the pads
is turned with its +y end toward the right pad, and lining the pads up with it turns tool +x
toward tool -y, a negative rotation about tool +z. So

    translation_m = (0, +dy_mm, -dz_mm) / 1000,   rotation_rpy_rad = (0, 0, -beta_rad),

x and the other two angles untouched (closing the jaws takes care of them, §III-B). Checked in
the world: with the opposite sign a rolling pin turned 20 degrees against the pads ended 37
degrees off.

Limits. The translation's length is limited to ``max_translation_mm`` (15 mm by default, its
direction kept) and beta to +-``max_rotation_rad`` (35 degrees): one grid shifts at most 5 cells
(10 mm) a pad, and the paper tested angle errors up to 30 degrees, so the limits only stop a
corrupted reading from throwing the arm far.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from graspio.control.regrasp.correction import Correction
from graspio.drivers.interfaces import Frame

Vector3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class CorrectionLimits:
    """The largest correction move sent to the arm."""

    max_translation_mm: float = 15.0
    max_rotation_rad: float = math.radians(35.0)


@dataclass(frozen=True, slots=True)
class ToolMove:
    """A relative arm move: ``translation_m`` and ``rotation_rpy_rad`` in ``frame``."""

    translation_m: Vector3
    rotation_rpy_rad: Vector3
    frame: Frame = Frame.TOOL
    clamped: bool = False
    """The correction exceeded a limit and was cut down to it."""


def tool_move(correction: Correction, limits: CorrectionLimits | None = None) -> ToolMove:
    """The tool-frame move that applies ``correction`` (see the module docstring)."""
    lim = limits or CorrectionLimits()
    y_mm = correction.dy_mm + 0.0
    z_mm = -correction.dz_mm + 0.0  # pad +z (toward the palm) is tool -z; + 0.0 drops -0.0
    length_mm = math.hypot(y_mm, z_mm)
    clamped = False
    if length_mm > lim.max_translation_mm:
        scale = lim.max_translation_mm / length_mm
        y_mm, z_mm = y_mm * scale, z_mm * scale
        clamped = True
    beta = correction.beta_rad + 0.0
    if abs(beta) > lim.max_rotation_rad:
        beta = math.copysign(lim.max_rotation_rad, beta)
        clamped = True
    return ToolMove(
        translation_m=(0.0, y_mm / 1000.0, z_mm / 1000.0),
        rotation_rpy_rad=(0.0, 0.0, -beta + 0.0),
        frame=Frame.TOOL,
        clamped=clamped,
    )
