"""The simulated wrist behind the Arm interface, in lock-step: moves land where asked, in the
frame asked, and a command outside the arm's limits is refused before anything moves."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import pytest
from graspio.drivers.errors import CommandRangeError, LifecycleError, NotActiveError
from graspio.drivers.interfaces import Arm, Frame, LifecycleState, Pose
from graspio.emulators.world.scene import parse_scene
from graspio.tools.lockstep import LockstepRig, lockstep_rig

SCENE = parse_scene(
    {
        "name": "arm",
        "table": {},
        "hand": {"model": "2f-85", "position_mm": [0, 0, 300], "rpy_deg": [180, 0, 0]},
    }
)


@pytest.fixture
def rig() -> Iterator[LockstepRig]:
    with lockstep_rig(SCENE, devices=()) as rig:
        yield rig


def _active(rig: LockstepRig) -> Arm:
    arm = rig.arm()
    arm.open()
    arm.activate()
    return arm


def test_the_adapter_is_an_arm_with_a_lifecycle(rig: LockstepRig) -> None:
    arm: Arm = rig.arm()
    assert arm.lifecycle_state is LifecycleState.CLOSED
    with pytest.raises(NotActiveError):
        arm.move_relative((0.0, 0.0, 0.01))
    with pytest.raises(LifecycleError):
        arm.activate()  # not open yet
    arm.open()
    arm.activate()
    assert arm.lifecycle_state is LifecycleState.ACTIVE
    arm.close()
    assert arm.lifecycle_state is LifecycleState.CLOSED


def test_a_pose_move_lands_on_the_pose_and_takes_the_trapezoid_time(rig: LockstepRig) -> None:
    arm = _active(rig)
    start = rig.clock.now()
    target = Pose((0.1, -0.05, 0.25), (math.pi, 0.0, 0.3))
    state = arm.move_to(target, speed_m_s=0.1)
    elapsed = rig.clock.now() - start
    assert state.pose.position_m == pytest.approx(target.position_m, abs=5e-4)
    assert state.pose.rpy_rad[2] == pytest.approx(0.3, abs=2e-3)
    assert not state.moving
    distance = math.dist((0, 0, 0.3), target.position_m)
    assert elapsed >= distance / 0.1  # never faster than the speed limit


def test_tool_frame_moves_follow_the_tool_axes(rig: LockstepRig) -> None:
    arm = _active(rig)
    before = arm.update().pose.position_m
    # Tool +z points down at the table (rpy 180, 0, 0): +20 mm in the tool frame is 20 mm down.
    after = arm.move_relative((0.0, 0.0, 0.02), frame=Frame.TOOL).pose.position_m
    assert after[2] == pytest.approx(before[2] - 0.02, abs=5e-4)
    # Tool +y is world -y here.
    after_y = arm.move_relative((0.0, 0.01, 0.0)).pose.position_m
    assert after_y[1] == pytest.approx(after[1] - 0.01, abs=5e-4)
    lifted = arm.move_relative((0.0, 0.0, 0.05), frame=Frame.BASE).pose.position_m
    assert lifted[2] == pytest.approx(after_y[2] + 0.05, abs=5e-4)


def test_velocity_moves_hold_the_twist_for_the_duration(rig: LockstepRig) -> None:
    arm = _active(rig)
    before = arm.update().pose.position_m
    after = arm.move_velocity((0.05, 0.0, 0.0), duration_s=0.4).pose.position_m
    assert after[0] - before[0] == pytest.approx(0.02, abs=1e-3)


@pytest.mark.parametrize(
    ("move", "says"),
    [
        (lambda a: a.move_to(Pose((0.0, 0.0, 0.3)), speed_m_s=5.0), "speed"),
        (lambda a: a.move_to(Pose((0.0, 0.0, -0.2))), "workspace"),
        (lambda a: a.move_relative((2.0, 0.0, 0.0)), "workspace"),
        (lambda a: a.move_velocity((1.0, 0.0, 0.0), duration_s=1.0), "limits"),
        (lambda a: a.move_velocity((0.01, 0.0, 0.0), duration_s=-1.0), "duration"),
    ],
)
def test_out_of_range_commands_are_refused_before_moving(rig: LockstepRig, move, says) -> None:  # type: ignore[no-untyped-def]
    arm = _active(rig)
    before = arm.update()
    with pytest.raises(CommandRangeError, match=says):
        move(arm)
    after = arm.update()
    assert after.pose == before.pose
    assert not after.moving


def test_a_rotation_bound_move_never_steps_back_along_its_path(rig: LockstepRig) -> None:
    # 5 mm and a half turn at 0.5 rad/s: the rotation sets the time, the line is slowed to it.
    hand = rig.built.hand
    assert hand is not None
    wrist = hand.wrist
    start = wrist.target[0]
    goal = (start[0] + 0.005, start[1], start[2])
    duration = wrist.move_to(
        goal,
        wrist.quaternion((math.pi, 0.0, 1.5)),
        speed_m_s=0.1,
        angular_speed_rad_s=0.5,
        accel_m_s2=1.0,
    )
    assert duration == pytest.approx(3.0)
    covered = []
    world = rig.built.world
    while wrist.moving:
        world.step()
        covered.append(wrist.target[0][0] - start[0])
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(covered))
    assert covered[-1] == pytest.approx(0.005, abs=1e-9)
    assert len(covered) == pytest.approx(duration * world.config.physics_hz, abs=2)
