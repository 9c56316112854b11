"""The simulated wrist behind the Arm interface: moves land where asked, in the frame asked, with
no settle time unless asked; a move started without waiting runs on while other devices are
read (lock-step) or while the host polls (real time); a twist lapses at its deadline unless
renewed; a command outside the arm's limits is refused before anything moves."""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Iterator

import pytest
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import (
    CommandRangeError,
    DeviceTimeoutError,
    LifecycleError,
    NotActiveError,
)
from graspio.drivers.interfaces import Arm, Frame, LifecycleState, Pose
from graspio.drivers.remodel import RemodelProximityFinger
from graspio.emulators.world.build import build_world
from graspio.emulators.world.realtime import RealtimeStepper
from graspio.emulators.world.scene import load_scene, parse_scene
from graspio.tools.lockstep import LockstepRig, lockstep_rig
from graspio.tools.sim_arm import SimArm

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
    with pytest.raises(NotActiveError):
        arm.move_relative((0.0, 0.0, 0.01), wait=False)
    with pytest.raises(NotActiveError):
        arm.move_twist((0.01, 0.0, 0.0), deadline_s=0.1)
    assert not arm.update().moving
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
    state = arm.move_to(target, speed_m_s=0.1, settle_s=0.05)
    elapsed = rig.clock.now() - start
    assert state is not None
    assert state.pose.position_m == pytest.approx(target.position_m, abs=5e-4)
    assert state.pose.rpy_rad[2] == pytest.approx(0.3, abs=2e-3)
    assert not state.moving
    distance = math.dist((0, 0, 0.3), target.position_m)
    assert elapsed >= distance / 0.1 + 0.05  # never faster than the speed limit, then the rest


def test_a_blocking_move_returns_when_its_trajectory_ends_with_no_settle(rig: LockstepRig) -> None:
    arm = _active(rig)
    wrist = rig.built.hand.wrist  # type: ignore[union-attr]
    dt = rig.built.world.dt_s
    # 30 mm at 0.1 m/s and 1 m/s^2: 0.3 s cruising plus 0.1 s of ramps.
    z0 = wrist.target[0][2]
    start = rig.clock.now()
    state = arm.move_relative((0.0, 0.0, 0.03), frame=Frame.BASE, speed_m_s=0.1)
    elapsed = rig.clock.now() - start
    assert state is not None and not state.moving
    assert 0.4 - 1e-9 <= elapsed <= 0.4 + 2 * dt  # the trajectory's time, no fixed 50 ms after
    assert wrist.target[0][2] == pytest.approx(z0 + 0.03, abs=1e-9)
    assert state.pose.position_m[2] == pytest.approx(z0 + 0.03, abs=1e-3)  # just behind it


def test_a_move_started_without_waiting_runs_on_and_can_be_polled_or_waited(
    rig: LockstepRig,
) -> None:
    arm = _active(rig)
    start = rig.clock.now()
    assert arm.move_relative((0.0, 0.0, 0.04), frame=Frame.BASE, wait=False) is None
    assert rig.clock.now() == start  # returned at once: no simulated time passed
    heights = []
    while (state := arm.update()).moving:
        heights.append(state.pose.position_m[2])
        rig.clock.sleep(0.05)
        assert rig.clock.now() - start < 2.0
    assert len(heights) >= 5
    assert all(b > a for a, b in itertools.pairwise(heights))  # rising between the reads
    assert state.pose.position_m[2] == pytest.approx(0.34, abs=1e-3)
    # A second move, then waited for: the wait returns at its end.
    arm.move_relative((0.0, 0.0, -0.04), frame=Frame.BASE, wait=False)
    assert arm.update().moving
    done = arm.wait_for_motion(settle_s=0.05)
    assert not done.moving
    assert done.pose.position_m[2] == pytest.approx(0.30, abs=5e-4)
    assert arm.wait_for_motion().pose.position_m == pytest.approx(done.pose.position_m, abs=1e-4)


def test_a_wait_shorter_than_the_move_stops_the_arm_and_says_so(rig: LockstepRig) -> None:
    arm = _active(rig)
    arm.move_relative((0.0, 0.0, 0.05), frame=Frame.BASE, speed_m_s=0.05, wait=False)
    with pytest.raises(DeviceTimeoutError):
        arm.wait_for_motion(timeout_s=0.2)
    assert not arm.update().moving


def test_a_twist_not_renewed_stops_at_its_deadline(rig: LockstepRig) -> None:
    arm = _active(rig)
    before = arm.update().pose.position_m
    arm.move_twist((0.05, 0.0, 0.0), deadline_s=0.1)
    assert arm.update().moving
    rig.clock.sleep(0.5)  # the host goes silent for five deadlines
    state = arm.update()
    assert not state.moving
    assert state.pose.position_m[0] - before[0] == pytest.approx(0.005, abs=5e-4)
    rig.clock.sleep(0.2)
    assert arm.update().pose.position_m[0] == pytest.approx(state.pose.position_m[0], abs=1e-4)


def test_a_renewed_twist_keeps_moving_and_lapses_after_the_last_renewal(rig: LockstepRig) -> None:
    arm = _active(rig)
    wrist = rig.built.hand.wrist  # type: ignore[union-attr]
    x0 = wrist.target[0][0]
    for _ in range(10):  # renewed every 50 ms with a 100 ms deadline, for 0.5 s
        arm.move_twist((0.04, 0.0, 0.0), deadline_s=0.1)
        rig.clock.sleep(0.05)
        assert arm.update().moving
    state = arm.wait_for_motion(settle_s=0.05)
    # 0.45 s of renewals and the last twist's 0.1 s: 0.55 s at 40 mm/s.
    assert wrist.target[0][0] - x0 == pytest.approx(0.022, abs=1e-6)
    assert state.pose.position_m[0] - x0 == pytest.approx(0.022, abs=5e-4)


def test_a_tool_frame_twist_follows_the_tool_axes(rig: LockstepRig) -> None:
    arm = _active(rig)
    before = arm.update().pose.position_m
    arm.move_twist((0.0, 0.0, 0.05), frame=Frame.TOOL, deadline_s=0.2)  # tool +z is down
    after = arm.wait_for_motion(settle_s=0.05).pose.position_m
    assert after[2] - before[2] == pytest.approx(-0.01, abs=5e-4)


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
    start = rig.clock.now()
    after = arm.move_velocity((0.05, 0.0, 0.0), duration_s=0.4).pose.position_m
    assert after[0] - before[0] == pytest.approx(0.02, abs=1e-3)
    assert rig.clock.now() - start <= 0.4 + 2 * rig.built.world.dt_s  # no settle unless asked


@pytest.mark.parametrize(
    ("move", "says"),
    [
        (lambda a: a.move_to(Pose((0.0, 0.0, 0.3)), speed_m_s=5.0), "speed"),
        (lambda a: a.move_to(Pose((0.0, 0.0, -0.2))), "workspace"),
        (lambda a: a.move_relative((2.0, 0.0, 0.0)), "workspace"),
        (lambda a: a.move_to(Pose((0.0, 0.0, 0.3)), speed_m_s=math.nan), "speed"),
        (lambda a: a.move_to(Pose((0.0, 0.0, 0.3)), angular_speed_rad_s=0.0), "angular"),
        (lambda a: a.move_relative((0.0, 0.0, math.inf)), "translation"),
        (lambda a: a.move_relative(rotation_rpy_rad=(0.0, math.nan, 0.0)), "rotation"),
        (lambda a: a.move_relative((0.0, 0.0, 0.01), timeout_s=math.nan), "timeout"),
        (lambda a: a.move_relative((0.0, 0.0, 0.01), settle_s=-0.1), "settle"),
        (lambda a: a.move_relative((0.0, 0.0, 0.01), settle_s=math.inf, wait=False), "settle"),
        (lambda a: a.move_velocity((1.0, 0.0, 0.0), duration_s=1.0), "linear_m_s"),
        (lambda a: a.move_velocity((0.01, 0.0, 0.0), duration_s=-1.0), "duration"),
        (lambda a: a.move_twist((0.2, 0.2, 0.0), deadline_s=0.1), "length"),
        (lambda a: a.move_twist((0.0, 0.0, 0.0), (0.0, 0.0, 2.0), deadline_s=0.1), "angular"),
        (lambda a: a.move_twist((math.nan, 0.0, 0.0), deadline_s=0.1), "linear"),
        (lambda a: a.move_twist((0.01, 0.0, 0.0), deadline_s=0.0), "deadline"),
        (lambda a: a.move_twist((0.01, 0.0, 0.0), deadline_s=math.inf), "deadline"),
        (lambda a: a.move_twist((0.01, 0.0, 0.0), deadline_s=61.0), "deadline"),
        (lambda a: a.move_twist((0.0, 0.0, -0.2), deadline_s=2.0), "workspace"),
        (lambda a: a.wait_for_motion(timeout_s=-1.0), "timeout"),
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


def test_a_tof_finger_sees_the_card_recede_while_a_started_move_runs() -> None:
    # Calibration card: the REMODEL finger's down-looking ToF sensor 50 mm above a grey card.
    with (
        lockstep_rig(load_scene("calibration-card"), devices=("remodel-proximity",)) as card,
        RemodelProximityFinger(card.url("remodel-proximity"), clock=card.clock) as finger,
    ):
        arm = _active(card)
        first = finger.poll().ranges_mm[0]
        assert first is not None and 45 <= first <= 55
        assert (
            arm.move_relative((0.0, 0.0, 0.025), frame=Frame.BASE, speed_m_s=0.02, wait=False)
            is None
        )
        seen: list[tuple[float, int]] = []
        while arm.update().moving:
            reading = finger.poll().ranges_mm[0]  # the read itself advances simulated time
            assert reading is not None
            seen.append((arm.update().pose.position_m[2], reading))
            assert len(seen) < 500
        # Reads during the move saw the card go away, step by step, before the move ended.
        assert len({r for _, r in seen}) >= 10
        assert seen[-1][1] - seen[0][1] >= 15
        assert all(b[0] >= a[0] for a, b in itertools.pairwise(seen))
        last = finger.poll().ranges_mm[0]
        assert last is not None and 70 <= last <= 80


def test_a_real_time_arm_moves_while_the_host_polls_and_a_twist_lapses() -> None:
    with build_world(SCENE, settle_s=0.0) as built:
        stepper = RealtimeStepper(built.world)
        done = threading.Event()

        def loop() -> None:
            while not done.is_set():
                time.sleep(min(stepper.tick(), 0.01))

        thread = threading.Thread(target=loop, name="world-loop")
        thread.start()
        try:
            arm = SimArm(built.hand.wrist, REAL_CLOCK, run_on_world=stepper.call)  # type: ignore[union-attr]
            arm.open()
            arm.activate()
            z0 = arm.update().pose.position_m[2]
            arm.move_relative((0.0, 0.0, 0.02), frame=Frame.BASE, speed_m_s=0.1, wait=False)
            polls = 0
            while arm.update().moving:
                polls += 1
                REAL_CLOCK.sleep(0.01)
                assert polls < 1000  # 10 s at most: the move takes 0.3 s
            end = arm.wait_for_motion(settle_s=0.05)
            assert polls >= 1
            assert end.pose.position_m[2] - z0 == pytest.approx(0.02, abs=5e-4)
            x0 = built.hand.wrist.target[0][0]  # type: ignore[union-attr]
            arm.move_twist((0.05, 0.0, 0.0), deadline_s=0.1)
            REAL_CLOCK.sleep(0.4)  # silent: the world ends the twist at its deadline
            assert not arm.update().moving
            # The deadline is world time, so the distance is exact however late the host is.
            x1 = stepper.call(lambda: built.hand.wrist.target[0][0])  # type: ignore[union-attr]
            assert x1 - x0 == pytest.approx(0.005, abs=1e-6)
            arm.close()
        finally:
            done.set()
            thread.join(timeout=10)
