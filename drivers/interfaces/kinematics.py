"""Forward kinematics of the hands, for control code: where links, sensors and pads are.

A controller that reasons about a sensor's reading (paper 000's proximity triangle, paper 002's
ToF behind a REMODEL finger) needs the sensor's pose, and it may read only these interfaces, never
the world (ARCHITECTURE.md, layers). So each hand's published geometry
(specs/reference/sim-pybullet.md §1) is written out again here as a kinematic model from joint
state: `kinematics_bh8280`, `kinematics_hande` and `kinematics_2f85`. The world keeps its own
description made from the same numbers; tests/world/test_kinematics*.py holds the two together.

Frames. Every frame a model returns is expressed in the hand's tool frame, the frame
`Arm.update().pose` reports, so a frame in the arm's base frame is ``tool_pose @ frame``
(`Frame3.from_pose`). The conventions, the same on every hand:

- a link frame is the link's joint frame (where the world's physics puts the link);
- a sensor frame has its origin at the sensor's window and +z along its optical axis (a range
  is measured along +z); +x is the link's x made orthogonal to the axis, or the link's z where
  the axis lies along the link's x;
- a pad frame has its origin at the pad's centre on its face, +z the face's outward normal
  (into what it touches) and +y toward the fingertip (x = y cross z); each model says where its
  rows and columns run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar

from graspio.drivers.interfaces.arm import Pose
from graspio.drivers.interfaces.gripper import GripperState

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]
"""A rotation matrix, row-major: ``m[i][j]`` is row i, column j; the columns are the frame's
axes in its parent."""

_IDENTITY: Matrix3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_ORTHONORMAL_TOLERANCE = 1e-6


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Sequence[float], b: Sequence[float]) -> Vector3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(v: Sequence[float]) -> Vector3:
    n = math.sqrt(_dot(v, v))
    if not n > 1e-12:
        raise ValueError(f"cannot normalise a zero vector {tuple(v)!r}")
    return (v[0] / n, v[1] / n, v[2] / n)


def _vec(v: Sequence[float]) -> Vector3:
    if len(v) != 3:
        raise ValueError(f"a 3-vector needs three numbers, got {tuple(v)!r}")
    return (float(v[0]), float(v[1]), float(v[2]))


def _matmul(a: Matrix3, b: Matrix3) -> Matrix3:
    c0, c1, c2 = _transpose(b)
    return (
        (_dot(a[0], c0), _dot(a[0], c1), _dot(a[0], c2)),
        (_dot(a[1], c0), _dot(a[1], c1), _dot(a[1], c2)),
        (_dot(a[2], c0), _dot(a[2], c1), _dot(a[2], c2)),
    )


def _transpose(m: Matrix3) -> Matrix3:
    return (
        (m[0][0], m[1][0], m[2][0]),
        (m[0][1], m[1][1], m[2][1]),
        (m[0][2], m[1][2], m[2][2]),
    )


def _apply(m: Matrix3, v: Sequence[float]) -> Vector3:
    return (_dot(m[0], v), _dot(m[1], v), _dot(m[2], v))


@dataclass(frozen=True, slots=True)
class Frame3:
    """A rigid frame in its parent: ``position_m`` (origin, m) and ``rotation`` (its axes as the
    columns of a 3x3 matrix, row-major). Compose with ``@``: ``a @ b`` is b's frame seen from a's
    parent, for b given in a."""

    position_m: Vector3 = (0.0, 0.0, 0.0)
    rotation: Matrix3 = _IDENTITY

    def __post_init__(self) -> None:
        values = (*self.position_m, *(v for row in self.rotation for v in row))
        if len(self.position_m) != 3 or len(self.rotation) != 3 or len(values) != 12:
            raise ValueError("Frame3 needs a 3-vector and a 3x3 matrix")
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"Frame3 needs finite numbers, got {self!r}")
        product = _matmul(_transpose(self.rotation), self.rotation)
        error = max(abs(product[i][j] - _IDENTITY[i][j]) for i in range(3) for j in range(3))
        if error > _ORTHONORMAL_TOLERANCE or _dot(_cross(*self.axes[:2]), self.axes[2]) < 0:
            raise ValueError(f"Frame3.rotation is not a rotation matrix: {self.rotation!r}")

    # -- construction ---------------------------------------------------------------------------

    @staticmethod
    def translation(position_m: Sequence[float]) -> Frame3:
        return Frame3(_vec(position_m))

    @staticmethod
    def about_x(angle_rad: float, position_m: Sequence[float] = (0.0, 0.0, 0.0)) -> Frame3:
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        return Frame3(_vec(position_m), ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)))

    @staticmethod
    def about_z(angle_rad: float, position_m: Sequence[float] = (0.0, 0.0, 0.0)) -> Frame3:
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        return Frame3(_vec(position_m), ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))

    @staticmethod
    def from_axes(
        position_m: Sequence[float], x: Sequence[float], y: Sequence[float], z: Sequence[float]
    ) -> Frame3:
        """The frame whose axes are ``x``, ``y``, ``z`` (unit, right-handed) in the parent."""
        return Frame3(
            _vec(position_m),
            (
                (float(x[0]), float(y[0]), float(z[0])),
                (float(x[1]), float(y[1]), float(z[1])),
                (float(x[2]), float(y[2]), float(z[2])),
            ),
        )

    @staticmethod
    def looking_along(
        position_m: Sequence[float], axis: Sequence[float], across: Sequence[float]
    ) -> Frame3:
        """A sensor frame: +z along ``axis``, +x the part of ``across`` orthogonal to it."""
        z = _unit(axis)
        along = _dot(across, z)
        x = _unit(tuple(a - along * b for a, b in zip(across, z, strict=True)))
        return Frame3.from_axes(position_m, x, _cross(z, x), z)

    @staticmethod
    def from_quaternion(position_m: Sequence[float], xyzw: Sequence[float]) -> Frame3:
        """From a unit quaternion (x, y, z, w), as pybullet and ROS write them."""
        x, y, z, w = (float(v) for v in xyzw)
        n = math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / n, y / n, z / n, w / n
        return Frame3(
            _vec(position_m),
            (
                (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
                (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
                (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
            ),
        )

    @staticmethod
    def from_pose(pose: Pose) -> Frame3:
        """An arm's `Pose`: roll, pitch, yaw extrinsic x-y-z, R = Rz(yaw) Ry(pitch) Rx(roll)."""
        roll, pitch, yaw = pose.rpy_rad
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        return Frame3(
            pose.position_m,
            (
                (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
                (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
                (-sp, cp * sr, cp * cr),
            ),
        )

    # -- use ------------------------------------------------------------------------------------

    def __matmul__(self, other: Frame3) -> Frame3:
        rotation = _matmul(self.rotation, other.rotation)
        return Frame3(self.transform_point(other.position_m), rotation)

    def inverse(self) -> Frame3:
        rt = _transpose(self.rotation)
        px, py, pz = _apply(rt, self.position_m)
        return Frame3((-px, -py, -pz), rt)

    def transform_point(self, point_m: Sequence[float]) -> Vector3:
        """A point given in this frame, in the parent."""
        x, y, z = _apply(self.rotation, point_m)
        return (x + self.position_m[0], y + self.position_m[1], z + self.position_m[2])

    def rotate(self, vector: Sequence[float]) -> Vector3:
        """A direction given in this frame, in the parent."""
        return _apply(self.rotation, vector)

    @property
    def axes(self) -> tuple[Vector3, Vector3, Vector3]:
        """The x, y and z axes in the parent (the rotation's columns)."""
        t = _transpose(self.rotation)
        return t[0], t[1], t[2]

    @property
    def z_axis(self) -> Vector3:
        return self.axes[2]

    @property
    def quaternion_xyzw(self) -> tuple[float, float, float, float]:
        """The rotation as a unit quaternion (x, y, z, w), w >= 0."""
        m = self.rotation
        trace = m[0][0] + m[1][1] + m[2][2]
        if trace > 0:
            s = 2 * math.sqrt(1 + trace)
            q = ((m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, s / 4)
        elif m[0][0] >= m[1][1] and m[0][0] >= m[2][2]:
            s = 2 * math.sqrt(1 + m[0][0] - m[1][1] - m[2][2])
            q = (s / 4, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s, (m[2][1] - m[1][2]) / s)
        elif m[1][1] >= m[2][2]:
            s = 2 * math.sqrt(1 + m[1][1] - m[0][0] - m[2][2])
            q = ((m[0][1] + m[1][0]) / s, s / 4, (m[1][2] + m[2][1]) / s, (m[0][2] - m[2][0]) / s)
        else:
            s = 2 * math.sqrt(1 + m[2][2] - m[0][0] - m[1][1])
            q = ((m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, s / 4, (m[1][0] - m[0][1]) / s)
        return q if q[3] >= 0 else (-q[0], -q[1], -q[2], -q[3])

    def angle_to_rad(self, other: Frame3) -> float:
        """The angle of the rotation taking this frame's axes onto ``other``'s (rad, 0..pi)."""
        relative = _matmul(_transpose(self.rotation), other.rotation)
        c = (relative[0][0] + relative[1][1] + relative[2][2] - 1) / 2
        return math.acos(min(max(c, -1.0), 1.0))

    def distance_to_m(self, other: Frame3) -> float:
        return math.dist(self.position_m, other.position_m)


J_contra = TypeVar("J_contra", contravariant=True)


class HandKinematics(Protocol[J_contra]):
    """A hand's forward kinematics from its joint state ``J`` (each model names its own joint
    state type and how to make one from the driver's snapshot). All frames are in the hand's
    tool frame; names are the model's (``"F1.distal"``, ``"left.tof0"``, ...)."""

    def link_frames(self, joints: J_contra) -> Mapping[str, Frame3]:
        """Every link's frame, the base included."""
        ...

    def sensor_frames(self, joints: J_contra) -> Mapping[str, Frame3]:
        """Every ranging sensor's frame (+z its optical axis)."""
        ...

    def pad_frames(self, joints: J_contra) -> Mapping[str, Frame3]:
        """Every tactile pad's frame (+z out of its face, +y toward the fingertip)."""
        ...


@dataclass(frozen=True, slots=True)
class JawOpening:
    """A parallel gripper's joint state: the distance between its pad faces (mm, 0 closed), as
    `GripperState.position_mm` reports it; the fingers move symmetrically about the tool frame."""

    opening_mm: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.opening_mm) or self.opening_mm < 0:
            raise ValueError(f"JawOpening.opening_mm must be finite and >= 0: {self.opening_mm!r}")

    @staticmethod
    def from_gripper_state(state: GripperState) -> JawOpening:
        """The joint state of one `Gripper.update()` snapshot."""
        return JawOpening(max(state.position_mm, 0.0))
