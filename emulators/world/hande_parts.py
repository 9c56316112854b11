"""The Hand-E with REMODEL fingers: its dimensions, masses, motor figures and link indices.

Kept apart from `hande` (the pybullet body) so its plants (`hande_plants`), which `hande`
builds, import these without importing `hande` back: one import order, no cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

BASE_MASS_KG = 0.864
BASE_HALF_M = (0.025, 0.045, 0.0495)
FINGER_MASS_KG = 0.038
PAD_MASS_KG = 0.004
NAIL_MASS_KG = 0.002
STROKE_M = 0.025
"""Travel of one finger: 0 (pads touching) .. 25 mm."""
JOINT_Z_M = 0.099 - BASE_HALF_M[2]
"""Finger joints 99 mm above the base's mounting face (ros-industrial xacro)."""
TIP_Z_M = 0.050
"""The fingertip plane, in the finger frame (teeth included)."""
TOOL_Z_M = JOINT_Z_M + TIP_Z_M
PAD_Z_M = 0.036
"""Pad centre along the finger; the pad face is the finger frame's y = 0 plane."""
PAD_HALF_M = (0.010, 0.001, 0.0095)
TAXEL_PITCH_M = 0.00355
TAXEL_ROWS = TAXEL_COLS = 5
TEETH_X_M = (-0.006, 0.002)
"""Teeth centres across the finger; the turned right finger puts its own at +6 and -2 mm."""
TOOTH_HALF_M = (0.00125, 0.0036, 0.0006)
TOOTH_PITCH_RAD = math.atan2(-4.0, 6.0)
"""The teeth slope from 4 mm inside the pad face at the tip up to the plate, 4 mm higher."""
NAIL_Z_M = 0.048
TOF_SENSORS_M: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((0.0, 0.012, 0.047), (0.0, 0.0, 1.0)),  # 0: down the finger, 3 mm behind the tips
    ((0.0, 0.016, 0.036), (0.0, 1.0, 0.0)),  # 1: out of the rear face
    ((0.011, 0.012, 0.036), (1.0, 0.0, 0.0)),  # 2: side
    ((-0.011, 0.012, 0.036), (-1.0, 0.0, 0.0)),  # 3: other side
)
"""(origin, direction) of the four VL6180X in the finger frame, by the board's CE index."""
PAD_FRICTION = 1.0
NAIL_FRICTION = 0.3
GEAR_MAX_FORCE_N = 1000.0
MAX_FORCE_N = 185.0
FOLLOW_GAIN = 1.0
"""Share of a finger's position error its velocity motor closes in one physics step."""
TARGET_TOLERANCE_M = 0.00002
CONTACT_N = 0.05
"""Contact force that counts as a finger blocked by what it pushes on."""
SETTLE_M_S = 0.005
"""Finger speed once both fingers touch what they close on, until they are at rest."""
REST_M_S = 0.002
"""The fingers must be this still before the jaws switch to pushing at the force limit: a joint
force applied while they still move (or before contact) throws them through the object."""
DEVICES = ("robotiq", "remodel-tactile", "remodel-proximity")
FINGERS = ("left", "right")


@dataclass(frozen=True, slots=True)
class FingerLinks:
    """Link indices of one finger: the prismatic finger, its pad and its fingernail."""

    name: str
    finger: int
    pad: int
    nail: int


LINKS = {"left": FingerLinks("left", 0, 1, 2), "right": FingerLinks("right", 3, 4, 5)}


def taxel_points_m() -> tuple[tuple[float, float, float], ...]:
    """The 25 taxel centres on the pad face, in the pad link's frame, row-major, row 0 nearest
    the fingertip (+z), column 0 at -x."""
    half = (TAXEL_ROWS - 1) / 2
    return tuple(
        ((c - half) * TAXEL_PITCH_M, 0.0, (half - r) * TAXEL_PITCH_M)
        for r in range(TAXEL_ROWS)
        for c in range(TAXEL_COLS)
    )
