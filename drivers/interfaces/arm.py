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
    """A commanded motion (pose move or twist) is running. When it has just ended, the wrist
    may still be coming to rest behind its trajectory: ask a wait for ``settle_s``."""


class Arm(Lifecycle, Protocol):
    """A wrist moved in Cartesian space.

    Pose moves (`move_to`, `move_relative`) block by default until the motion ends (or their
    bounded ``timeout_s``) and return the state then; with ``wait=False`` they start the motion
    and return None at once, and `update` (``moving``) or `wait_for_motion` tell when it ends.
    A twist (`move_twist`) holds until it is replaced or its deadline passes, when the wrist
    stops by itself, so a host that goes silent never leaves the arm moving. A new motion
    replaces the one in progress, starting from where the wrist is commanded to be. No motion
    waits for the wrist to come to rest after its trajectory unless asked (``settle_s``).

    Every number is checked before anything moves: a speed outside the limits, a target (or a
    twist's reach by its deadline) outside the workspace, a NaN, raise `CommandRangeError`;
    motion before activation raises `NotActiveError`."""

    @property
    def limits(self) -> ArmLimits: ...

    def update(self) -> ArmState:
        """Read the wrist's pose and velocity and return the snapshot (no motion started)."""
        ...

    def move_to(
        self,
        pose: Pose,
        *,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        wait: bool = True,
        timeout_s: float | None = None,
        settle_s: float = 0.0,
    ) -> ArmState | None:
        """Move in a straight line (and a uniform rotation) to ``pose``. With ``wait``: bounded
        by ``timeout_s`` (default: the trajectory's time and a second), then ``settle_s`` more,
        and the state returned; without, None at once."""
        ...

    def move_relative(
        self,
        translation_m: Vector3 = (0.0, 0.0, 0.0),
        rotation_rpy_rad: Vector3 = (0.0, 0.0, 0.0),
        *,
        frame: Frame = Frame.TOOL,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        wait: bool = True,
        timeout_s: float | None = None,
        settle_s: float = 0.0,
    ) -> ArmState | None:
        """Move by an offset from the commanded pose, in ``frame``; a rotation turns about the
        tool frame's origin. ``wait``, ``timeout_s`` and ``settle_s`` as for `move_to`."""
        ...

    def move_twist(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        deadline_s: float,
        frame: Frame = Frame.BASE,
    ) -> None:
        """Start a constant twist (a tool-frame twist is turned into the base frame now) and
        return at once. It holds until the next motion command replaces it or until
        ``deadline_s`` seconds from now, when the wrist stops where the twist took it; renew it
        (call again) before then to keep moving."""
        ...

    def move_velocity(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        duration_s: float,
        frame: Frame = Frame.BASE,
        settle_s: float = 0.0,
    ) -> ArmState:
        """Move at a constant twist for ``duration_s``, then stop; blocks until then (and
        ``settle_s`` more) and returns the state."""
        ...

    def wait_for_motion(self, timeout_s: float | None = None, *, settle_s: float = 0.0) -> ArmState:
        """Wait until the present motion ends (at once when none runs), then ``settle_s``
        more; bounded by ``timeout_s`` (default: the motion's remaining time and a second). On
        timeout the wrist is stopped and `DeviceTimeoutError` raised."""
        ...

    def stop(self) -> None:
        """Stop where the wrist is."""
        ...
