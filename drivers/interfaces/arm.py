"""The arm that carries a hand (ARCHITECTURE.md "Seams": the arm).

In every paper the arm (WAM, UR5e, KUKA KR10) only carries the hand, so control needs a wrist
moved in Cartesian space: pose moves and velocity moves, both under limits. Poses are the tool
frame's pose in the arm's base frame: a position in m and an orientation as roll, pitch, yaw in
rad (extrinsic x-y-z, as ROS's RPY). A relative move may be given in the base frame or in the tool
frame at the start of the move.

The tool frame of a gripper: +z along the approach (from the palm out toward the fingertips), +x
along the closing line from the left finger (pad 0) to the right finger (pad 1), +y = z x x. A
hand's own documentation names its tool frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

from graspio.drivers.interfaces.core import Lifecycle

Vector3 = tuple[float, float, float]


class Frame(Enum):
    """Where a relative move's offsets are measured."""

    BASE = "base"
    TOOL = "tool"


@dataclass(frozen=True, slots=True)
class Pose:
    """A tool pose in the base frame: ``position_m`` (x, y, z) and ``rpy_rad`` (roll, pitch,
    yaw; extrinsic x-y-z)."""

    position_m: Vector3 = (0.0, 0.0, 0.0)
    rpy_rad: Vector3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name, values in (("position_m", self.position_m), ("rpy_rad", self.rpy_rad)):
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise ValueError(f"Pose.{name} needs three finite numbers, got {values!r}")


@dataclass(frozen=True, slots=True)
class ArmLimits:
    """What the arm refuses: speeds above these, and targets outside the workspace box."""

    max_speed_m_s: float
    max_angular_speed_rad_s: float
    workspace_min_m: Vector3
    workspace_max_m: Vector3
    max_acceleration_m_s2: float = field(default=1.0)

    def contains(self, position_m: Vector3) -> bool:
        return all(
            lo <= p <= hi
            for p, lo, hi in zip(
                position_m, self.workspace_min_m, self.workspace_max_m, strict=True
            )
        )


@dataclass(frozen=True, slots=True)
class ArmState:
    """One snapshot of the wrist."""

    timestamp_s: float
    pose: Pose
    linear_velocity_m_s: Vector3
    angular_velocity_rad_s: Vector3
    moving: bool


class Arm(Lifecycle, Protocol):
    """A wrist moved in Cartesian space. Moves block until done (or their bounded timeout) and
    return the final state; an out-of-range speed or a target outside the workspace raises
    `CommandRangeError` before anything moves."""

    @property
    def limits(self) -> ArmLimits: ...

    def update(self) -> ArmState:
        """Read the wrist's pose and velocity and return the snapshot."""
        ...

    def move_to(
        self,
        pose: Pose,
        *,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        timeout_s: float | None = None,
    ) -> ArmState:
        """Move in a straight line (and a uniform rotation) to ``pose``."""
        ...

    def move_relative(
        self,
        translation_m: Vector3 = (0.0, 0.0, 0.0),
        rotation_rpy_rad: Vector3 = (0.0, 0.0, 0.0),
        *,
        frame: Frame = Frame.TOOL,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        timeout_s: float | None = None,
    ) -> ArmState:
        """Move by an offset from the present pose, in ``frame``; a rotation turns about the
        tool frame's origin."""
        ...

    def move_velocity(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        duration_s: float,
        frame: Frame = Frame.BASE,
    ) -> ArmState:
        """Move at a constant twist for ``duration_s``, then stop."""
        ...

    def stop(self) -> None:
        """Stop where the wrist is."""
        ...
