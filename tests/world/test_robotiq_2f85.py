"""The Robotiq 2F-85 in the world with paper 003's 11 x 11 pads (issue 5): the model, and the jaws
and pads through the real firmware and drivers on the lock-step rig.

Scenes are a table, one box and the gripper pointing down with its tool frame (between the pad
centres) where each test needs it: ``parse_scene``, no shipped scene. With rpy (180, 0, 0) the tool
frame's +y is the world's -y and +z the world's -z, so row 0 (the fingertip, tool +z) is the pads'
lowest row and column 0 (tool -y) looks toward the world's +y.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest
from graspio.drivers.interfaces import Frame, MoveOutcome, MoveResult, TactileSample
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.emulators.firmware.tactile_pads import PadFrontEnd
from graspio.emulators.world.build import build_world
from graspio.emulators.world.robotiq_2f85 import STROKE_MM, Robotiq2F85
from graspio.emulators.world.robotiq_2f85_plants import TAXEL_AREA_MM2, PadPlant
from graspio.emulators.world.scene import Scene, parse_scene
from graspio.tools.lockstep import LockstepRig, lockstep_rig

BOX_HEIGHT_MM = 60.0
GRIP_FORCE_N = 40.0
CLOSE_SPEED_MM_S = 50.0
LIT_COUNTS = 100
"""A taxel whose counts rose this much over its open-jaw reading is pressed (10 kPa)."""
DARK_COUNTS = 20
"""A taxel untouched stays within this of its open-jaw reading (7 sigma of the noise)."""


def box_scene(
    width_mm: float | None = 50.0,
    *,
    depth_mm: float = 60.0,
    mass_kg: float = 0.2,
    friction: float = 0.6,
    hand_y_mm: float = 0.0,
    hand_z_mm: float = BOX_HEIGHT_MM - 20.0,
) -> Scene:
    """A ``width_mm`` (grasp axis, x) by ``depth_mm`` (y) by 60 mm box on a table (none if
    ``width_mm`` is None) and the 2F-85 open around it, its pad centres at (0, y, z) mm."""
    data: dict[str, Any] = {
        "name": "2f85-box",
        "seed": 5,
        "table": {"size_mm": [400, 400, 40]},
        "hand": {"model": "2f-85", "position_mm": [0, hand_y_mm, hand_z_mm]},
    }
    if width_mm is not None:
        data["object"] = [
            {
                "name": "box",
                "mass_kg": mass_kg,
                "friction": friction,
                "position_mm": [0, 0, BOX_HEIGHT_MM / 2],
                "part": [{"shape": "box", "size_mm": [width_mm, depth_mm, BOX_HEIGHT_MM]}],
            }
        ]
    return parse_scene(data)


def hand_of(rig: LockstepRig) -> Robotiq2F85:
    hand = rig.built.hand
    assert isinstance(hand, Robotiq2F85)
    return hand


@contextmanager
def gripper_on(scene: Scene) -> Iterator[tuple[LockstepRig, RobotiqGripper, TactilePads]]:
    """A rig for ``scene`` with the activated gripper and the pads streaming at 50 Hz."""
    with (
        lockstep_rig(scene, devices=("robotiq", "tactile-pads")) as rig,
        RobotiqGripper(rig.url("robotiq"), clock=rig.clock) as gripper,
        TactilePads(rig.url("tactile-pads"), clock=rig.clock, rate_hz=50) as pads,
    ):
        gripper.activate()
        pads.activate()
        yield rig, gripper, pads


def pad_pair(pads: TactilePads) -> dict[int, TactileSample]:
    """The next frame of each pad (a cycle sends pad 0, then pad 1)."""
    frames: dict[int, TactileSample] = {}
    while len(frames) < 2:
        sample = pads.read()
        frames[sample.pad_id] = sample
    return frames


def close_and_press(
    scene: Scene,
) -> tuple[MoveResult, list[np.ndarray], list[np.ndarray], list[float]]:
    """Close on the scene's box at 40 N: the move's result, the plant's pressure maps (kPa),
    the frames' rise over the open-jaw reference (counts) and each finger's contact force (N)."""
    with gripper_on(scene) as (rig, gripper, pads):
        reference = pad_pair(pads)
        result = gripper.close_jaws(CLOSE_SPEED_MM_S, GRIP_FORCE_N)
        assert isinstance(result, MoveResult)
        rig.clock.sleep(0.2)
        pads.read_all()
        pressed = pad_pair(pads)
        plant = rig.built.plant("tactile-pads")
        assert isinstance(plant, PadPlant)
        pressure = [plant.pad_pressure_kpa(pad, rig.clock.now()) for pad in (0, 1)]
        # Under the pads' grip bound the fingers press the solver with less than the motor's
        # force; the maps carry the motor's (robotiq_2f85_plants.PadGrip).
        hand = rig.built.hand
        assert isinstance(hand, Robotiq2F85)
        limit = hand.grip_limit_n
        scale = 1.0 if limit is None else max(1.0, hand.command_force_n / limit)
        forces = [plant.normal_force_n(pad) * scale for pad in (0, 1)]
    rise = [
        pressed[pad].taxels.astype(np.int64) - reference[pad].taxels.astype(np.int64)
        for pad in (0, 1)
    ]
    return result, pressure, rise, forces


# -- the model --------------------------------------------------------------------------------


def test_the_model_has_two_prismatic_fingers_85_mm_open_within_their_limits() -> None:
    with build_world(box_scene(None, hand_z_mm=150.0)) as built:
        hand = built.hand
        assert isinstance(hand, Robotiq2F85)
        p = built.world.p
        assert hand.devices() == ("robotiq", "tactile-pads")
        assert p.getNumJoints(hand.body) == 2
        joints = [p.getJointInfo(hand.body, j) for j in (0, 1)]
        assert [j[2] for j in joints] == [p.JOINT_PRISMATIC] * 2
        assert [tuple(j[13]) for j in joints] == [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)]
        assert STROKE_MM == 85.0
        assert hand.opening_mm() == pytest.approx(85.0, abs=0.01)
        # The hardest the model drives the fingers into an end of travel: a squeeze at the
        # 2F-85's top force with nothing between them. The limits stop both at 42.5 mm.
        hand.squeeze(235.0)
        built.world.settle(3.0)
        q_left, q_right = hand.joint_positions()
        assert q_left == pytest.approx(0.0425, abs=0.0005)
        assert q_right == pytest.approx(0.0425, abs=0.0005)
        assert hand.opening_mm() == pytest.approx(0.0, abs=1.0)
        hand.command(STROKE_MM, 235.0)
        built.world.settle(1.0)
        q_left, q_right = hand.joint_positions()
        assert min(q_left, q_right) > -0.0005
        assert hand.opening_mm() == pytest.approx(85.0, abs=1.0)


# -- the jaws through the firmware and the driver -----------------------------------------------


@pytest.mark.parametrize("width_mm", [30.0, 50.0, 70.0])
def test_closing_jaws_stop_on_a_box_at_its_width(width_mm: float) -> None:
    with (
        lockstep_rig(box_scene(width_mm), devices=("robotiq", "tactile-pads")) as rig,
        RobotiqGripper(rig.url("robotiq"), clock=rig.clock) as gripper,
    ):
        gripper.activate()
        result = gripper.close_jaws(CLOSE_SPEED_MM_S, GRIP_FORCE_N)
        assert isinstance(result, MoveResult)
        assert result.outcome is MoveOutcome.OBJECT_CLOSING
        assert result.state.object_detected
        assert result.position_mm == pytest.approx(width_mm, abs=1.5)
        assert hand_of(rig).opening_mm() == pytest.approx(width_mm, abs=1.5)


def test_with_nothing_between_them_the_jaws_close_fully() -> None:
    with (
        lockstep_rig(box_scene(None), devices=("robotiq", "tactile-pads")) as rig,
        RobotiqGripper(rig.url("robotiq"), clock=rig.clock) as gripper,
    ):
        gripper.activate()
        result = gripper.close_jaws(CLOSE_SPEED_MM_S, GRIP_FORCE_N)
        assert isinstance(result, MoveResult)
        assert result.outcome is MoveOutcome.AT_TARGET
        assert not result.state.object_detected
        assert result.position_mm == pytest.approx(0.0, abs=1.0)
        assert hand_of(rig).opening_mm() == pytest.approx(0.0, abs=1.0)


# -- the pads ----------------------------------------------------------------------------------


def test_a_box_under_the_fingertip_half_lights_the_rows_near_row_0() -> None:
    # The box's top 1 mm above the pad centres: it covers rows 0..4 (tool z 10..2 mm).
    result, pressure, rise, _ = close_and_press(box_scene(hand_z_mm=BOX_HEIGHT_MM + 1.0))
    assert result.outcome is MoveOutcome.OBJECT_CLOSING
    for pad in (0, 1):
        assert (pressure[pad][:4] > 0).all(), pressure[pad]
        assert (pressure[pad][7:] == 0).all(), pressure[pad]
        assert (rise[pad][:4] > LIT_COUNTS).all(), rise[pad]
        assert (np.abs(rise[pad][7:]) < DARK_COUNTS).all(), rise[pad]


def test_a_box_to_the_tool_frames_minus_y_lights_the_columns_near_column_0() -> None:
    # A 30 mm deep box centred 16 mm along tool -y (world +y of the hand): columns 0..4.
    result, pressure, rise, _ = close_and_press(box_scene(depth_mm=30.0, hand_y_mm=-16.0))
    assert result.outcome is MoveOutcome.OBJECT_CLOSING
    for pad in (0, 1):
        assert (pressure[pad][:, :4] > 0).all(), pressure[pad]
        assert (pressure[pad][:, 7:] == 0).all(), pressure[pad]
        assert (rise[pad][:, :4] > LIT_COUNTS).all(), rise[pad]
        assert (np.abs(rise[pad][:, 7:]) < DARK_COUNTS).all(), rise[pad]


def test_the_pressure_over_the_pad_sums_to_the_grip_force() -> None:
    _, pressure, rise, forces = close_and_press(box_scene())
    gain = PadFrontEnd().gain_counts_per_kpa
    for pad in (0, 1):
        # kPa x mm^2 / 1000 is N: the map shares the finger's (motor's) force out exactly.
        plant_n = float(pressure[pad].sum()) * TAXEL_AREA_MM2 / 1000
        assert plant_n == pytest.approx(forces[pad], rel=1e-9)
        assert plant_n == pytest.approx(GRIP_FORCE_N, rel=0.15)
        # Through the frames: the counts' rise over the gain, noise and rounding aside.
        frames_n = float(rise[pad].sum()) / gain * TAXEL_AREA_MM2 / 1000
        assert frames_n == pytest.approx(plant_n, rel=0.05)


# -- determinism -------------------------------------------------------------------------------


def grasp_trace(scene: Scene) -> tuple[list[tuple[Any, ...]], list[bytes]]:
    """The same commands on a fresh rig: the jaws' status and world opening after every frame
    pair, and every tactile frame's taxels as bytes."""
    trace: list[tuple[Any, ...]] = []
    frames: list[bytes] = []
    with gripper_on(scene) as (rig, gripper, pads):
        gripper.close_jaws(CLOSE_SPEED_MM_S, GRIP_FORCE_N, wait=False)
        for _ in range(40):
            for pad, sample in sorted(pad_pair(pads).items()):
                frames.append(bytes([pad]) + sample.taxels.tobytes())
            state = gripper.update()
            trace.append(
                (state.motion, state.position_count, state.current_ma, hand_of(rig).opening_mm())
            )
    return trace, frames


def test_two_fresh_rigs_given_the_same_commands_replay_the_same_grasp() -> None:
    first = grasp_trace(box_scene())
    second = grasp_trace(box_scene())
    assert first[0] == second[0]
    assert first[1] == second[1]
    assert any(row[0].value != "moving" for row in first[0])  # the jaws did reach the box


# -- the grip bound ----------------------------------------------------------------------------


def lift_mm(hand_z_mm: float) -> float:
    """How far a 1 kg box rose when the arm lifted 100 mm, grasped at ``hand_z_mm``."""
    scene = box_scene(mass_kg=1.0, friction=0.8, hand_z_mm=hand_z_mm)
    with (
        lockstep_rig(scene, devices=("robotiq", "tactile-pads")) as rig,
        RobotiqGripper(rig.url("robotiq"), clock=rig.clock) as gripper,
    ):
        world = rig.built.world
        start_z = world.position_m("box")[2]
        gripper.activate()
        result = gripper.close_jaws(CLOSE_SPEED_MM_S, GRIP_FORCE_N)
        assert isinstance(result, MoveResult)
        assert result.outcome is MoveOutcome.OBJECT_CLOSING
        arm = rig.arm()
        arm.open()
        arm.activate()
        try:
            arm.move_relative((0.0, 0.0, 0.1), frame=Frame.BASE)
            rig.clock.sleep(0.5)
        finally:
            arm.close()
        return (world.position_m("box")[2] - start_z) * 1000


def test_a_heavy_box_on_a_sliver_of_the_pads_slips_and_held_well_covered_it_lifts() -> None:
    # Sliver: the box's top 5 mm above the pad centres, so only rows 0..2 touch it.
    assert lift_mm(BOX_HEIGHT_MM + 5.0) < 30.0
    assert lift_mm(BOX_HEIGHT_MM - 20.0) > 90.0
