"""The simulated wrist: the arm that carries the hand, as a Cartesian trajectory (ARCHITECTURE.md
"Seams": the arm).

The hand is a free body held by a fixed constraint at its tool frame; before each physics step the
constraint's target moves along the commanded trajectory, so the hand goes where the arm would
take it and still feels contacts. Pose moves follow a straight line with a trapezoidal speed
profile (speed and acceleration limits) and a uniform slerp of the orientation over the same time;
a twist holds a constant velocity until it is replaced or its deadline (in world time) passes,
and the step that crosses the deadline ends it there, so a host that stops renewing it cannot
leave the wrist moving for more than one physics step past it. The constraint force is what a
wrist F/T sensor measures (`wrench_n`). tools adapts this class to `drivers.interfaces.Arm`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from graspio.emulators.world.engine import World

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

DEFAULT_MAX_FORCE_N = 2000.0
"""How hard the arm holds the wrist on its path: far above any grasp force, like a position-
controlled industrial arm."""


@dataclass(frozen=True, slots=True)
class _Segment:
    t0: float
    p0: np.ndarray
    p1: np.ndarray
    q0: Quat
    q1: Quat
    duration: float
    accel_time: float
    v_peak: float
    length: float


@dataclass(frozen=True, slots=True)
class _Twist:
    t0: float
    p0: np.ndarray
    q0: Quat
    linear: np.ndarray
    angular: np.ndarray
    duration: float
    """From ``t0`` to the deadline (s of world time)."""


def _trapezoid(length: float, v_max: float, a_max: float) -> tuple[float, float, float]:
    """(duration, acceleration time, peak speed) of a rest-to-rest move over ``length``."""
    if length <= 0:
        return 0.0, 0.0, 0.0
    t_acc = v_max / a_max
    if a_max * t_acc * t_acc >= length:  # never reaches v_max: a triangle
        t_acc = math.sqrt(length / a_max)
        return 2 * t_acc, t_acc, a_max * t_acc
    return length / v_max + t_acc, t_acc, v_max


def _progress(seg: _Segment, t: float) -> float:
    """Distance covered along the segment at time ``t`` over its length (0..1)."""
    if seg.duration <= 0:
        return 1.0
    tau = min(max(t - seg.t0, 0.0), seg.duration)
    if seg.length <= 0:
        return tau / seg.duration
    a = seg.v_peak / seg.accel_time if seg.accel_time > 0 else 0.0
    if tau < seg.accel_time:
        s = 0.5 * a * tau * tau
    elif tau <= seg.duration - seg.accel_time:
        s = 0.5 * a * seg.accel_time**2 + seg.v_peak * (tau - seg.accel_time)
    else:
        rest = seg.duration - tau
        s = seg.length - 0.5 * a * rest * rest
    return min(max(s / seg.length, 0.0), 1.0)


class SimWrist:
    """The wrist of hand ``body``; ``tool_offset_m``/``tool_rpy_rad`` place the tool frame in
    the hand's base frame. Starts holding the hand where it is."""

    def __init__(
        self,
        world: World,
        body: int,
        *,
        tool_offset_m: Vec3 = (0.0, 0.0, 0.0),
        tool_rpy_rad: Vec3 = (0.0, 0.0, 0.0),
        max_force_n: float = DEFAULT_MAX_FORCE_N,
    ) -> None:
        self.world = world
        self.body = body
        p = world.p
        # pybullet reports a base's pose at its centre of mass: put the tool frame relative
        # to that (the link frame is the COM frame less the base's inertial offset).
        info = p.getDynamicsInfo(body, -1)
        inv_pos, inv_orn = p.invertTransform(info[3], info[4])
        tool_pos, tool_orn = p.multiplyTransforms(
            inv_pos, inv_orn, list(tool_offset_m), p.getQuaternionFromEuler(tool_rpy_rad)
        )
        self._tool_pos = tuple(float(v) for v in tool_pos)
        self._tool_orn = tuple(float(v) for v in tool_orn)
        self.max_force_n = max_force_n
        pos, orn = self.tool_pose()
        self._target_p = np.array(pos)
        self._target_q: Quat = orn
        self._motion: _Segment | _Twist | None = None
        self.constraint = int(
            p.createConstraint(
                body,
                -1,
                -1,
                -1,
                p.JOINT_FIXED,
                [0, 0, 0],
                parentFramePosition=self._tool_pos,
                childFramePosition=pos,
                parentFrameOrientation=self._tool_orn,
                childFrameOrientation=orn,
            )
        )
        p.changeConstraint(self.constraint, maxForce=max_force_n)
        world.add_step_hook(self._on_step)

    # -- reading ------------------------------------------------------------------------------

    def tool_pose(self) -> tuple[Vec3, Quat]:
        """The tool frame's pose in the world now (position m, quaternion x y z w)."""
        p = self.world.p
        pos, orn = p.getBasePositionAndOrientation(self.body)
        tp, tq = p.multiplyTransforms(pos, orn, self._tool_pos, self._tool_orn)
        return (float(tp[0]), float(tp[1]), float(tp[2])), (
            float(tq[0]),
            float(tq[1]),
            float(tq[2]),
            float(tq[3]),
        )

    def tool_velocity(self) -> tuple[Vec3, Vec3]:
        lin, ang = self.world.p.getBaseVelocity(self.body)
        return (float(lin[0]), float(lin[1]), float(lin[2])), (
            float(ang[0]),
            float(ang[1]),
            float(ang[2]),
        )

    def tool_pose_rpy(self) -> tuple[Vec3, Vec3]:
        """The tool pose now as (position m, roll pitch yaw rad; extrinsic x-y-z)."""
        pos, orn = self.tool_pose()
        rpy = self.world.p.getEulerFromQuaternion(orn)
        return pos, (float(rpy[0]), float(rpy[1]), float(rpy[2]))

    def quaternion(self, rpy_rad: Sequence[float]) -> Quat:
        q = self.world.p.getQuaternionFromEuler([float(a) for a in rpy_rad])
        return float(q[0]), float(q[1]), float(q[2]), float(q[3])

    def relative_target(
        self, translation_m: Sequence[float], rotation_rpy_rad: Sequence[float], *, tool_frame: bool
    ) -> tuple[Vec3, Quat]:
        """The pose ``translation_m`` and ``rotation_rpy_rad`` away from the commanded pose: in
        the tool frame (``tool_frame``) or the base frame; rotations turn about the tool's
        origin (in the tool frame: about the tool's own axes)."""
        p = self.world.p
        pos, orn = self.target
        dq = self.quaternion(rotation_rpy_rad)
        if tool_frame:
            new_pos, new_orn = p.multiplyTransforms(pos, orn, list(translation_m), dq)
        else:
            new_pos = [a + b for a, b in zip(pos, translation_m, strict=True)]
            _, new_orn = p.multiplyTransforms([0, 0, 0], dq, [0, 0, 0], orn)
        return (float(new_pos[0]), float(new_pos[1]), float(new_pos[2])), (
            float(new_orn[0]),
            float(new_orn[1]),
            float(new_orn[2]),
            float(new_orn[3]),
        )

    def to_base_frame(self, vector: Sequence[float]) -> Vec3:
        """A tool-frame vector expressed in the base frame (the commanded orientation)."""
        p = self.world.p
        rotated, _ = p.multiplyTransforms([0, 0, 0], self.target[1], list(vector), [0, 0, 0, 1])
        return float(rotated[0]), float(rotated[1]), float(rotated[2])

    @property
    def target(self) -> tuple[Vec3, Quat]:
        t = self._target_p
        return (float(t[0]), float(t[1]), float(t[2])), self._target_q

    @property
    def moving(self) -> bool:
        return self._motion is not None

    def finishes_at_s(self) -> float:
        """World time the present motion ends (now when idle)."""
        m = self._motion
        return self.world.t_s if m is None else m.t0 + m.duration

    def wrench_n(self) -> tuple[float, float, float, float, float, float]:
        """The force and torque the arm applies to hold the hand (world frame, N and N m): with
        the hand's weight tared off, what a wrist F/T sensor reports."""
        f = self.world.p.getConstraintState(self.constraint)
        return (float(f[0]), float(f[1]), float(f[2]), float(f[3]), float(f[4]), float(f[5]))

    # -- commanding ---------------------------------------------------------------------------

    def move_to(
        self,
        position_m: Sequence[float],
        orientation: Quat,
        *,
        speed_m_s: float,
        angular_speed_rad_s: float,
        accel_m_s2: float,
    ) -> float:
        """Start a pose move from the present target; returns its duration (s)."""
        if speed_m_s <= 0 or angular_speed_rad_s <= 0 or accel_m_s2 <= 0:
            raise ValueError("wrist speeds and acceleration must be positive")
        p0 = self._target_p.copy()
        p1 = np.asarray(position_m, dtype=float)
        length = float(np.linalg.norm(p1 - p0))
        q0 = self._target_q
        angle = _angle_between(q0, orientation)
        duration, t_acc, v_peak = _trapezoid(length, speed_m_s, accel_m_s2)
        t_rot = angle / angular_speed_rad_s
        if t_rot > duration:
            # Rotation-bound: the slower trapezoid that takes exactly t_rot (the smaller root
            # of L / v + v / a = T; a T^2 >= 4 L holds since the fast profile took less).
            a, big_t = accel_m_s2, t_rot
            v_peak = (a * big_t - math.sqrt(max(a * a * big_t * big_t - 4 * a * length, 0.0))) / 2
            t_acc = v_peak / a
            duration = big_t
        self._motion = _Segment(
            self.world.t_s, p0, p1, q0, orientation, duration, t_acc, v_peak, length
        )
        return duration

    def move_twist(
        self, linear_m_s: Sequence[float], angular_rad_s: Sequence[float], *, deadline_s: float
    ) -> float:
        """Hold a constant twist (base frame, m/s and rad/s) from the present target until
        ``deadline_s`` (world time) or the next command; returns how long it will hold (s)."""
        if not math.isfinite(deadline_s):
            raise ValueError("a twist needs a finite deadline")
        t0 = self.world.t_s
        duration = max(deadline_s - t0, 0.0)
        self._motion = _Twist(
            t0,
            self._target_p.copy(),
            self._target_q,
            np.asarray(linear_m_s, dtype=float),
            np.asarray(angular_rad_s, dtype=float),
            duration,
        )
        return duration

    def stop(self) -> None:
        """Hold where the wrist is commanded to be now."""
        self._motion = None

    def teleport(self, position_m: Sequence[float], orientation: Quat) -> None:
        """Put the hand somewhere at once (scene setup only, never during a grasp)."""
        p = self.world.p
        inv_p, inv_q = p.invertTransform(self._tool_pos, self._tool_orn)
        bp, bq = p.multiplyTransforms(position_m, orientation, inv_p, inv_q)
        p.resetBasePositionAndOrientation(self.body, bp, bq)
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
        self._motion = None
        self._target_p = np.asarray(position_m, dtype=float)
        self._target_q = orientation
        self._apply()

    # -- stepping -----------------------------------------------------------------------------

    def _on_step(self, t_s: float, dt_s: float) -> None:
        m = self._motion
        t = t_s + dt_s
        if isinstance(m, _Segment):
            s = _progress(m, t)
            self._target_p = m.p0 + (m.p1 - m.p0) * s
            tau = 1.0 if m.duration <= 0 else min(max((t - m.t0) / m.duration, 0.0), 1.0)
            self._target_q = _slerp(self.world, m.q0, m.q1, tau)
            if t >= m.t0 + m.duration:
                self._target_p, self._target_q = m.p1.copy(), m.q1
                self._motion = None
        elif isinstance(m, _Twist):
            tau = min(max(t - m.t0, 0.0), m.duration)
            self._target_p = m.p0 + m.linear * tau
            rot = m.angular * tau
            angle = float(np.linalg.norm(rot))
            if angle > 0:
                axis = rot / angle
                dq = (*(axis * math.sin(angle / 2)), math.cos(angle / 2))
                _, q = self.world.p.multiplyTransforms([0, 0, 0], dq, [0, 0, 0], m.q0)
                self._target_q = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            if t >= m.t0 + m.duration:
                self._motion = None
        self._apply()

    def _apply(self) -> None:
        self.world.p.changeConstraint(
            self.constraint,
            jointChildPivot=[float(v) for v in self._target_p],
            jointChildFrameOrientation=self._target_q,
            maxForce=self.max_force_n,
        )


def _angle_between(q0: Quat, q1: Quat) -> float:
    dot = abs(sum(a * b for a, b in zip(q0, q1, strict=True)))
    return 2.0 * math.acos(min(1.0, dot))


def _slerp(world: World, q0: Quat, q1: Quat, tau: float) -> Quat:
    a = np.asarray(q0, dtype=float)
    b = np.asarray(q1, dtype=float)
    dot = float(np.dot(a, b))
    if dot < 0:
        b, dot = -b, -dot
    if dot > 0.9995:
        q = a + (b - a) * tau
    else:
        theta = math.acos(dot)
        q = (math.sin((1 - tau) * theta) * a + math.sin(tau * theta) * b) / math.sin(theta)
    q = q / np.linalg.norm(q)
    return float(q[0]), float(q[1]), float(q[2]), float(q[3])
