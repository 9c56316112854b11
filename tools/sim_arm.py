"""The simulated wrist as a `drivers.interfaces.Arm` (ARCHITECTURE.md "Seams": the arm).

The world exposes the wrist's motion (`emulators.world.wrist.SimWrist`); this adapter gives it the
typed interface control code is written against: lifecycle, every number checked before anything
moves, moves that block (bounded, on the injected clock, with no settle time unless asked) or
start and return, twists that lapse at their deadline in world time. In lock-step runs the clock
is the simulated one and world calls are direct; in real-time runs `run_on_world` hands each call
to the thread that steps the world (`RealtimeStepper.call`), so pybullet is only ever called
there. In lock-step a motion that was started and returned runs on while the host reads other
devices: their reads advance the simulated clock, which steps the world.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from graspio.drivers import checks
from graspio.drivers.errors import (
    CommandRangeError,
    DeviceTimeoutError,
)
from graspio.drivers.interfaces import (
    ArmLimits,
    ArmState,
    Clock,
    Frame,
    LifecycleState,
    Pose,
)
from graspio.drivers.interfaces.arm import Vector3
from graspio.drivers.lifecycle import LifecycleMachine
from graspio.emulators.world.wrist import SimWrist

T = TypeVar("T")

DEFAULT_LIMITS = ArmLimits(
    max_speed_m_s=0.25,
    max_angular_speed_rad_s=1.5,
    workspace_min_m=(-0.6, -0.6, 0.0),
    workspace_max_m=(0.6, 0.6, 0.8),
    max_acceleration_m_s2=1.0,
)
"""A KR10-class arm carrying a hand over a table: 0.25 m/s Cartesian (collaborative speed)."""

DEFAULT_SPEED_M_S = 0.1
DEFAULT_ANGULAR_SPEED_RAD_S = 0.5
MAX_SETTLE_S = 10.0
"""The longest rest a caller may ask for after a motion (``settle_s``)."""
MAX_TWIST_S = 60.0
"""The longest a twist may hold without renewal, and a velocity move's longest duration."""
POLL_S = 0.01
"""Poll interval for the end of a motion (the physics step when that is shorter)."""


def _direct(fn: Callable[[], T]) -> T:
    return fn()


class SimArm:
    """`Arm` over a `SimWrist`."""

    def __init__(
        self,
        wrist: SimWrist,
        clock: Clock,
        *,
        limits: ArmLimits = DEFAULT_LIMITS,
        run_on_world: Callable[[Callable[[], Any]], Any] = _direct,
    ) -> None:
        self._wrist = wrist
        self._clock = clock
        self._limits = limits
        self._call = run_on_world
        self._life = LifecycleMachine("the arm")
        self._ends_at = clock.now()
        """Host-clock time the present motion is planned to end (where waits start polling)."""

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def lifecycle_state(self) -> LifecycleState:
        return self._life.state

    def open(self) -> None:
        if self._life.is_(LifecycleState.CLOSED):
            self._life.advance(LifecycleState.OPEN)

    def configure(self) -> None:
        self._life.advance(LifecycleState.CONFIGURED)

    def activate(self) -> None:
        if self._life.is_(LifecycleState.OPEN):
            self.configure()
        self._life.advance(LifecycleState.ACTIVE)

    def deactivate(self) -> None:
        if self._life.is_(LifecycleState.ACTIVE):
            self.stop()
            self._life.advance(LifecycleState.CONFIGURED)

    def close(self) -> None:
        if self._life.is_(LifecycleState.ACTIVE):
            self.stop()
        self._life.advance(LifecycleState.CLOSED)

    def _active(self) -> None:
        self._life.require_active("moving it")

    # -- reading ------------------------------------------------------------------------------

    @property
    def limits(self) -> ArmLimits:
        return self._limits

    def update(self) -> ArmState:
        def read() -> tuple[Any, Any, bool]:
            return self._wrist.tool_pose_rpy(), self._wrist.tool_velocity(), self._wrist.moving

        (pos, rpy), (lin, ang), moving = self._call(read)
        return ArmState(self._clock.now(), Pose(pos, rpy), lin, ang, moving)

    # -- checking -----------------------------------------------------------------------------

    def _speeds(self, speed: float | None, angular: float | None) -> tuple[float, float]:
        lim = self._limits
        v = DEFAULT_SPEED_M_S if speed is None else speed
        w = DEFAULT_ANGULAR_SPEED_RAD_S if angular is None else angular
        v = checks.finite_positive("speed_m_s", v, unit="m/s", high=lim.max_speed_m_s)
        w = checks.finite_positive(
            "angular_speed_rad_s", w, unit="rad/s", high=lim.max_angular_speed_rad_s
        )
        return v, w

    def _twist(self, linear: Vector3, angular: Vector3) -> tuple[Vector3, Vector3]:
        """Both vectors finite and their norms within the arm's speed limits."""
        lim = self._limits
        lin = _vector("linear_m_s", linear, lim.max_speed_m_s, "m/s")
        ang = _vector("angular_rad_s", angular, lim.max_angular_speed_rad_s, "rad/s")
        return lin, ang

    def _check_target(self, position: Vector3) -> None:
        if not self._limits.contains(position):
            lo, hi = self._limits.workspace_min_m, self._limits.workspace_max_m
            raise CommandRangeError(
                f"target {tuple(round(v, 4) for v in position)} m is outside the workspace "
                f"{lo}..{hi} m"
            )

    def _waits(self, timeout_s: float | None, settle_s: float) -> tuple[float | None, float]:
        return (
            checks.timeout_s_or_none("timeout_s", timeout_s),
            checks.finite_non_negative("settle_s", settle_s, high=MAX_SETTLE_S),
        )

    # -- moving -------------------------------------------------------------------------------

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
        v, w = self._speeds(speed_m_s, angular_speed_rad_s)
        bound, settle = self._waits(timeout_s, settle_s)
        self._active()
        self._check_target(pose.position_m)
        wrist = self._wrist
        self._started(
            self._call(
                lambda: wrist.move_to(
                    pose.position_m,
                    wrist.quaternion(pose.rpy_rad),
                    speed_m_s=v,
                    angular_speed_rad_s=w,
                    accel_m_s2=self._limits.max_acceleration_m_s2,
                )
            )
        )
        return self.wait_for_motion(bound, settle_s=settle) if wait else None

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
        v, w = self._speeds(speed_m_s, angular_speed_rad_s)
        offset = _vector("translation_m", translation_m, math.inf, "m")
        turn = _vector("rotation_rpy_rad", rotation_rpy_rad, math.inf, "rad")
        bound, settle = self._waits(timeout_s, settle_s)
        self._active()
        wrist = self._wrist
        tool = frame is Frame.TOOL

        def start() -> float:
            # Target and start in one call on the world's thread, so the offset is taken from
            # the target the move starts from even while another motion runs.
            position, orientation = wrist.relative_target(offset, turn, tool_frame=tool)
            self._check_target(position)
            return wrist.move_to(
                position,
                orientation,
                speed_m_s=v,
                angular_speed_rad_s=w,
                accel_m_s2=self._limits.max_acceleration_m_s2,
            )

        self._started(self._call(start))
        return self.wait_for_motion(bound, settle_s=settle) if wait else None

    def move_twist(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        deadline_s: float,
        frame: Frame = Frame.BASE,
    ) -> None:
        lin, ang = self._twist(linear_m_s, angular_rad_s)
        hold = checks.finite_positive("deadline_s", deadline_s, high=MAX_TWIST_S)
        self._active()
        self._started(self._start_twist(lin, ang, hold, frame))

    def move_velocity(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        duration_s: float,
        frame: Frame = Frame.BASE,
        settle_s: float = 0.0,
    ) -> ArmState:
        lin, ang = self._twist(linear_m_s, angular_rad_s)
        duration = checks.finite_non_negative("duration_s", duration_s, high=MAX_TWIST_S)
        _, settle = self._waits(None, settle_s)
        self._active()
        self._started(self._start_twist(lin, ang, duration, frame))
        return self.wait_for_motion(settle_s=settle)

    def _start_twist(self, lin: Vector3, ang: Vector3, hold_s: float, frame: Frame) -> float:
        """Start a twist held for ``hold_s`` (the deadline set in world time, on the world's
        thread); refused if it would leave the workspace by then."""
        wrist = self._wrist

        def start() -> float:
            base_lin, base_ang = lin, ang
            if frame is Frame.TOOL:
                base_lin, base_ang = wrist.to_base_frame(lin), wrist.to_base_frame(ang)
            (x, y, z), _ = wrist.target
            reach = (x + base_lin[0] * hold_s, y + base_lin[1] * hold_s, z + base_lin[2] * hold_s)
            self._check_target(reach)
            return wrist.move_twist(base_lin, base_ang, deadline_s=wrist.world.t_s + hold_s)

        result: float = self._call(start)
        return result

    def stop(self) -> None:
        self._call(self._wrist.stop)
        self._ends_at = self._clock.now()

    def wait_for_motion(self, timeout_s: float | None = None, *, settle_s: float = 0.0) -> ArmState:
        """Sleep to the motion's planned end, then poll ``moving`` at the physics step (a world
        running behind the clock ends it late, and the caller's bound is the one that counts)."""
        bound, settle = self._waits(timeout_s, settle_s)
        clock = self._clock
        remaining = max(self._ends_at - clock.now(), 0.0)
        limit = remaining + 1.0 if bound is None else bound
        deadline = clock.now() + limit
        clock.sleep(min(remaining, limit))
        poll = min(POLL_S, self._wrist.world.dt_s)
        while self._call(lambda: self._wrist.moving):
            if clock.now() >= deadline:
                self.stop()
                raise DeviceTimeoutError(f"the arm did not finish its move within {limit:.2f} s")
            clock.sleep(poll)
        if settle > 0:
            clock.sleep(settle)
        return self.update()

    def _started(self, duration_s: float) -> None:
        self._ends_at = self._clock.now() + duration_s


def _vector(name: str, values: Vector3, norm_max: float, unit: str) -> Vector3:
    """Three finite numbers whose length is at most ``norm_max``."""
    if not isinstance(values, tuple | list) or len(values) != 3:
        raise CommandRangeError(f"{name} {values!r} is not three numbers")
    x, y, z = (checks.finite_in_range(name, v, -norm_max, norm_max, unit=unit) for v in values)
    length = math.sqrt(x * x + y * y + z * z)
    if length > norm_max:
        raise CommandRangeError(
            f"{name} {(x, y, z)!r} has length {length:.4g} {unit}, above the arm's "
            f"{norm_max:g} {unit}"
        )
    return x, y, z
