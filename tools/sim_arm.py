"""The simulated wrist as a `drivers.interfaces.Arm` (ARCHITECTURE.md "Seams": the arm).

The world exposes the wrist's motion (`emulators.world.wrist.SimWrist`); this adapter gives it the
typed interface control code is written against: lifecycle, limits checked before anything moves,
blocking moves with bounded waits on the injected clock. In lock-step runs the clock is the
simulated one and world calls are direct; in real-time runs `run_on_world` hands each call to the
thread that steps the world (`RealtimeStepper.call`), so pybullet is only ever called there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from graspio.drivers.errors import (
    CommandRangeError,
    DeviceTimeoutError,
    LifecycleError,
    NotActiveError,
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
SETTLE_S = 0.05
"""After the trajectory ends, time allowed for the wrist to come to rest."""
POLL_S = 0.01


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
        self._state = LifecycleState.CLOSED

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def lifecycle_state(self) -> LifecycleState:
        return self._state

    def open(self) -> None:
        if self._state is LifecycleState.CLOSED:
            self._state = LifecycleState.OPEN

    def configure(self) -> None:
        self._need(LifecycleState.OPEN, LifecycleState.CONFIGURED)
        self._state = LifecycleState.CONFIGURED

    def activate(self) -> None:
        if self._state is LifecycleState.OPEN:
            self.configure()
        self._need(LifecycleState.CONFIGURED, LifecycleState.ACTIVE)
        self._state = LifecycleState.ACTIVE

    def deactivate(self) -> None:
        if self._state is LifecycleState.ACTIVE:
            self.stop()
            self._state = LifecycleState.CONFIGURED

    def close(self) -> None:
        if self._state is LifecycleState.ACTIVE:
            self.stop()
        self._state = LifecycleState.CLOSED

    def _need(self, *states: LifecycleState) -> None:
        if self._state not in states:
            wanted = " or ".join(s.value for s in states)
            raise LifecycleError(f"the arm is {self._state.value}; this needs it {wanted}")

    def _active(self) -> None:
        if self._state is not LifecycleState.ACTIVE:
            raise NotActiveError(f"the arm is {self._state.value}: activate it before moving")

    # -- reading ------------------------------------------------------------------------------

    @property
    def limits(self) -> ArmLimits:
        return self._limits

    def update(self) -> ArmState:
        def read() -> tuple[Any, Any, bool]:
            return self._wrist.tool_pose_rpy(), self._wrist.tool_velocity(), self._wrist.moving

        (pos, rpy), (lin, ang), moving = self._call(read)
        return ArmState(self._clock.now(), Pose(pos, rpy), lin, ang, moving)

    # -- moving -------------------------------------------------------------------------------

    def _speeds(self, speed: float | None, angular: float | None) -> tuple[float, float]:
        lim = self._limits
        v = DEFAULT_SPEED_M_S if speed is None else speed
        w = DEFAULT_ANGULAR_SPEED_RAD_S if angular is None else angular
        if not (0 < v <= lim.max_speed_m_s) or not math.isfinite(v):
            raise CommandRangeError(f"speed {v} m/s is outside 0..{lim.max_speed_m_s} m/s")
        if not (0 < w <= lim.max_angular_speed_rad_s) or not math.isfinite(w):
            raise CommandRangeError(
                f"angular speed {w} rad/s is outside 0..{lim.max_angular_speed_rad_s} rad/s"
            )
        return v, w

    def _check_target(self, position: Vector3) -> None:
        if not self._limits.contains(position):
            lo, hi = self._limits.workspace_min_m, self._limits.workspace_max_m
            raise CommandRangeError(
                f"target {tuple(round(v, 4) for v in position)} m is outside the workspace "
                f"{lo}..{hi} m"
            )

    def move_to(
        self,
        pose: Pose,
        *,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        timeout_s: float | None = None,
    ) -> ArmState:
        self._active()
        v, w = self._speeds(speed_m_s, angular_speed_rad_s)
        self._check_target(pose.position_m)
        wrist = self._wrist
        duration = self._call(
            lambda: wrist.move_to(
                pose.position_m,
                wrist.quaternion(pose.rpy_rad),
                speed_m_s=v,
                angular_speed_rad_s=w,
                accel_m_s2=self._limits.max_acceleration_m_s2,
            )
        )
        return self._wait(duration, timeout_s)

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
        self._active()
        v, w = self._speeds(speed_m_s, angular_speed_rad_s)
        wrist = self._wrist
        position, orientation = self._call(
            lambda: wrist.relative_target(
                translation_m, rotation_rpy_rad, tool_frame=frame is Frame.TOOL
            )
        )
        self._check_target(position)
        duration = self._call(
            lambda: wrist.move_to(
                position,
                orientation,
                speed_m_s=v,
                angular_speed_rad_s=w,
                accel_m_s2=self._limits.max_acceleration_m_s2,
            )
        )
        return self._wait(duration, timeout_s)

    def move_velocity(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        duration_s: float,
        frame: Frame = Frame.BASE,
    ) -> ArmState:
        self._active()
        speed = math.sqrt(sum(v * v for v in linear_m_s))
        turn = math.sqrt(sum(v * v for v in angular_rad_s))
        if speed > self._limits.max_speed_m_s or turn > self._limits.max_angular_speed_rad_s:
            raise CommandRangeError(
                f"twist {speed:.3f} m/s, {turn:.3f} rad/s exceeds the arm's limits"
            )
        if not (0 <= duration_s <= 60) or not math.isfinite(duration_s):
            raise CommandRangeError(f"duration {duration_s} s is outside 0..60 s")
        wrist = self._wrist

        def start() -> None:
            lin, ang = linear_m_s, angular_rad_s
            if frame is Frame.TOOL:
                lin, ang = wrist.to_base_frame(lin), wrist.to_base_frame(ang)
            (x, y, z), _ = wrist.target
            end = (x + lin[0] * duration_s, y + lin[1] * duration_s, z + lin[2] * duration_s)
            self._check_target(end)
            wrist.move_twist(lin, ang, duration_s=duration_s)

        self._call(start)
        return self._wait(duration_s, None)

    def stop(self) -> None:
        self._call(self._wrist.stop)

    def _wait(self, duration_s: float, timeout_s: float | None) -> ArmState:
        """Wait for the wrist to finish: at most ``timeout_s`` when the caller gives one (a
        world running behind the clock finishes the move late, and the caller's bound is the
        one that counts), else the move's own duration and a second."""
        clock = self._clock
        limit = duration_s + SETTLE_S + 1.0 if timeout_s is None else timeout_s
        deadline = clock.now() + limit
        clock.sleep(max(duration_s, 0.0))
        while self._call(lambda: self._wrist.moving):
            if clock.now() >= deadline:
                self.stop()
                raise DeviceTimeoutError(f"the arm did not finish its move within {limit:.2f} s")
            clock.sleep(POLL_S)
        clock.sleep(SETTLE_S)
        return self.update()
