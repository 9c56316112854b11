"""The Hand-E with REMODEL fingers: the body, the jaws through the real Robotiq firmware and
driver in lock-step, the taxels, the ToF rays, and replay.

Lock-step runs: the world is attached to a `SimulatedClock`; the devices are published in-process
on that clock and read by the real drivers, so reference timing costs no wall time.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator
from contextlib import ExitStack

import numpy as np
import pytest
from graspio.drivers.interfaces import MoveOutcome
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.firmware.remodel_proximity import remodel_proximity
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.hosts.inprocess import publishing, register_url_scheme
from graspio.emulators.range_plant import GREY, reading_mm
from graspio.emulators.world.build import BuiltWorld, build_world, spawn_table
from graspio.emulators.world.engine import World
from graspio.emulators.world.hande import (
    BASE_MASS_KG,
    DEVICES,
    LINKS,
    STROKE_M,
    TOOL_Z_M,
    HandE,
    build_hande,
)
from graspio.emulators.world.hande_plants import TAXEL_AREA_MM2, JawPlant, PadTaxelPlant
from graspio.emulators.world.hands import HAND_MODELS
from graspio.emulators.world.objects import ObjectSpec, Part, spawn
from graspio.emulators.world.range_world import fixed_range_plant
from graspio.emulators.world.scene import HandSpec, Scene, SceneError, TableSpec, load_scene

_names = itertools.count()
DOWN = (180.0, 0.0, 0.0)


@pytest.fixture(autouse=True)
def _url_scheme() -> None:
    register_url_scheme()


@pytest.fixture
def stack() -> Iterator[ExitStack]:
    with ExitStack() as s:
        yield s


def _lowered(scene: Scene, z_mm: float) -> Scene:
    """``scene`` with its hand's tool frame at (0, 0, ``z_mm``)."""
    assert scene.hand is not None
    hand = dataclasses.replace(scene.hand, position_mm=(0.0, 0.0, z_mm))
    return dataclasses.replace(scene, hand=hand)


def _world_with_stand(stack: ExitStack, box_mm: tuple[float, float, float]) -> World:
    """A table, a fixed stand (50 mm tall, narrow enough for the fingernails) and a 0.1 kg box of
    ``box_mm`` on it, its bottom at 50 mm."""
    world = stack.enter_context(World())
    spawn_table(world, TableSpec())
    stand_y = min(10.0, box_mm[1] - 10.0)
    spawn(
        world,
        ObjectSpec(
            "stand", (Part("box", (4.0, stand_y, 50.0)),), 0.0, position_mm=(0, 0, 25), fixed=True
        ),
    )
    spawn(
        world,
        ObjectSpec(
            "box",
            (Part("box", box_mm),),
            0.1,
            position_mm=(0, 0, 50 + box_mm[2] / 2),
            reflectivity=0.6,
        ),
    )
    return world


def _gripper(stack: ExitStack, world: World, hand: HandE) -> tuple[SimulatedClock, RobotiqGripper]:
    """The Robotiq firmware (model Hand-E) on the hand's jaw plant, in lock-step with the world,
    and the real driver on it, activated."""
    clock = SimulatedClock(world.t_s)
    world.attach(clock)
    bus = robotiq_bus({9: "Hand-E"}, plant=hand.plant("robotiq", {}), start_s=clock.now())
    url = stack.enter_context(publishing(f"hande-robotiq-{next(_names)}", bus, clock=clock))
    gripper = RobotiqGripper(url, model="Hand-E", clock=clock)
    gripper.open()
    stack.callback(gripper.close)
    gripper.activate()
    return clock, gripper


def _descend(clock: SimulatedClock, hand: HandE, z_m: float) -> None:
    pos, orn = hand.wrist.target
    duration = hand.wrist.move_to(
        (pos[0], pos[1], z_m), orn, speed_m_s=0.1, angular_speed_rad_s=1.0, accel_m_s2=1.0
    )
    clock.sleep(duration + 0.05)


def test_the_model_loads_with_its_numbers() -> None:
    assert HAND_MODELS["hand-e"] == "graspio.emulators.world.hande:build_hande"
    with build_world(load_scene("paper002-bench"), settle_s=0.0) as built:
        hand = built.hand
        assert isinstance(hand, HandE) and hand.name == "hand-e"
        assert built.devices() == DEVICES == ("robotiq", "remodel-tactile", "remodel-proximity")
        p = built.world.p
        assert p.getDynamicsInfo(hand.body, -1)[0] == pytest.approx(BASE_MASS_KG)
        assert p.getNumJoints(hand.body) == 6
        for finger in LINKS.values():
            info = p.getJointInfo(hand.body, finger.finger)
            assert info[2] == p.JOINT_PRISMATIC
            assert p.getJointState(hand.body, finger.finger)[0] == pytest.approx(STROKE_M)
        assert hand.opening_mm() == pytest.approx(50.0)
        position, _ = hand.wrist.tool_pose()
        assert position == pytest.approx((0.0, 0.037, 0.007), abs=1e-6)
        base, _ = p.getBasePositionAndOrientation(hand.body)
        assert base[2] == pytest.approx(0.007 + TOOL_Z_M, abs=1e-6)  # pointing down
        assert isinstance(built.plant("robotiq"), JawPlant)
        assert built.plant("robotiq") is built.plant("robotiq")
        with pytest.raises(SceneError, match="Hand-E"):
            hand.plant("robotiq", {"model": "2F-85"})
        with pytest.raises(SceneError, match="finger"):
            hand.plant("remodel-tactile", {"finger": "thumb"})
        with pytest.raises(SceneError):
            hand.plant("barrett", {})


def test_the_gear_keeps_the_fingers_centred_and_the_command_is_followed(
    stack: ExitStack,
) -> None:
    world = stack.enter_context(World())
    hand = build_hande(world, HandSpec("hand-e", position_mm=(0, 0, 200), rpy_deg=DOWN))
    hand.command(20.0, 50.0, 100.0)
    world.settle(0.5)
    left, right = hand.joint_positions_m()
    assert hand.opening_mm() == pytest.approx(20.0, abs=0.05)
    assert left == pytest.approx(right, abs=1e-5)
    with pytest.raises(SceneError, match="unknown option"):
        build_hande(world, HandSpec("hand-e", options={"stroke_mm": 80}))


@pytest.mark.parametrize(
    ("width_mm", "speed_mm_s", "force_n"),
    [
        (30.0, 150.0, 100.0),
        (20.0, 50.0, 20.0),
        (40.0, 100.0, 185.0),
    ],
)
def test_closing_on_a_box_stops_the_jaws_at_its_width(
    stack: ExitStack, width_mm: float, speed_mm_s: float, force_n: float
) -> None:
    world = _world_with_stand(stack, (60.0, width_mm, 40.0))
    hand = build_hande(world, HandSpec("hand-e", position_mm=(0, 0, 120), rpy_deg=DOWN))
    clock, gripper = _gripper(stack, world, hand)
    _descend(clock, hand, 0.044)  # fingertips 6 mm below the box, the pads on its sides
    result = gripper.close_jaws(speed_mm_s=speed_mm_s, force_n=force_n)
    assert result is not None and result.outcome is MoveOutcome.OBJECT_CLOSING
    assert result.position_mm == pytest.approx(width_mm, abs=1.0)
    clock.sleep(0.3)
    assert hand.gripping() == -1
    assert hand.opening_mm() == pytest.approx(width_mm, abs=0.3)
    left, right = hand.joint_positions_m()
    assert abs(left - right) < 0.001
    assert world.position_m("box")[2] == pytest.approx(0.050 + 0.020, abs=0.001)
    opened = gripper.open_jaws()
    assert opened is not None and opened.outcome is MoveOutcome.AT_TARGET
    clock.sleep(0.1)
    assert hand.opening_mm() == pytest.approx(50.0, abs=0.5)


def test_closing_on_nothing_reaches_the_target(stack: ExitStack) -> None:
    world = stack.enter_context(World())
    hand = build_hande(world, HandSpec("hand-e", position_mm=(0, 0, 200), rpy_deg=DOWN))
    clock, gripper = _gripper(stack, world, hand)
    result = gripper.move_mm(12.0, speed_mm_s=150.0, force_n=50.0)
    assert result is not None and result.outcome is MoveOutcome.AT_TARGET
    clock.sleep(0.05)
    assert hand.opening_mm() == pytest.approx(12.0, abs=0.1)
    assert hand.plant("robotiq", {}).stops == 0


def test_taxels_read_pressure_where_the_object_touches(stack: ExitStack) -> None:
    # A 5 mm wide box across the pad covers column 2 only; the pad carries the grip force.
    world = _world_with_stand(stack, (5.0, 24.0, 40.0))
    hand = build_hande(world, HandSpec("hand-e", position_mm=(0, 0, 44), rpy_deg=DOWN))
    pads = {name: PadTaxelPlant(hand, name) for name in LINKS}
    empty = np.array(pads["left"].taxel_pressure_kpa(world.t_s))
    assert not empty.any()
    hand.command(0.0, 40.0, 80.0)
    world.settle(0.6)
    assert hand.gripping() == -1
    for plant in pads.values():
        pressure = np.array(plant.taxel_pressure_kpa(world.t_s))
        assert pressure.shape == (5, 5)
        assert (pressure[:, 2] > 100.0).all()
        assert not pressure[:, [0, 1, 3, 4]].any()
        assert pressure.sum() * TAXEL_AREA_MM2 * 1e-3 == pytest.approx(40.0, rel=0.1)


def test_taxels_see_a_lifted_wire_in_one_row() -> None:
    # Pads centred on the wire at 32 mm: the middle row carries it (row 2 of 5).
    scene = _lowered(load_scene("paper002-lifted"), 18.0)
    with build_world(scene) as built:
        hand = built.hand
        assert isinstance(hand, HandE)
        hand.command(0.0, 20.0, 50.0)
        built.world.settle(1.5)  # 0.95 s to close, then settling on the wire
        assert hand.gripping() == -1
        assert hand.opening_mm() == pytest.approx(2.5, abs=0.3)
        pressure = np.array(built.plant("remodel-tactile").taxel_pressure_kpa(built.world.t_s))
        assert (pressure[2] > 0).all()
        assert not pressure[[0, 1, 3, 4]].any()


def test_the_tactile_finger_driver_reads_the_pressed_pad(stack: ExitStack) -> None:
    world = _world_with_stand(stack, (60.0, 30.0, 40.0))
    hand = build_hande(world, HandSpec("hand-e", position_mm=(0, 0, 44), rpy_deg=DOWN))
    clock = SimulatedClock(world.t_s)
    world.attach(clock)
    board = remodel_tactile(
        plant=hand.plant("remodel-tactile", {}), start_s=clock.now(), noise_counts=0.0
    )
    url = stack.enter_context(publishing(f"hande-tactile-{next(_names)}", board, clock=clock))
    finger = stack.enter_context(RemodelTactileFinger(url, clock=clock))
    rest = finger.poll().taxels
    assert (rest == 3000).all()
    hand.command(0.0, 50.0, 100.0)
    clock.sleep(0.5)
    pressed = finger.poll().taxels
    assert (pressed < rest).all()  # the box covers the whole pad


def test_a_tof_ray_reads_the_grey_card() -> None:
    with build_world(load_scene("calibration-card")) as built:
        plant = built.plant("remodel-proximity")
        distance, reflectivity = plant.target(0, built.world.t_s)
        assert distance == pytest.approx(50.0, abs=0.05)
        assert reflectivity == GREY
        assert plant.target(1, built.world.t_s) == (None, 0.0)  # out of the back: nothing
        assert plant.target(7, built.world.t_s) == (None, 0.0)  # no such sensor
        hand = built.hand
        assert hand is not None
        pos, orn = hand.wrist.target
        clock = SimulatedClock(built.world.t_s)
        built.world.attach(clock)
        duration = hand.wrist.move_to(
            (pos[0], pos[1], pos[2] + 0.025),
            orn,
            speed_m_s=0.05,
            angular_speed_rad_s=1.0,
            accel_m_s2=0.5,
        )
        clock.sleep(duration + 0.1)
        assert plant.target(0, clock.now())[0] == pytest.approx(75.0, abs=0.1)
        # A bare VL6180X on a stand, 40 mm over the card's face (at 62 mm).
        bare = fixed_range_plant(built.world, (30.0, 20.0, 102.0))
        assert bare.target(0, clock.now()) == pytest.approx((40.0, GREY), abs=0.05)


def test_the_proximity_finger_driver_reads_the_card(stack: ExitStack) -> None:
    built = stack.enter_context(build_world(load_scene("calibration-card")))
    clock = SimulatedClock(built.world.t_s)
    built.world.attach(clock)
    board = remodel_proximity(
        plant=built.plant("remodel-proximity"), start_s=clock.now(), noise_mm=0.0
    )
    url = stack.enter_context(publishing(f"hande-prox-{next(_names)}", board, clock=clock))
    finger = stack.enter_context(RemodelProximityFinger(url, clock=clock))
    sample = finger.poll()
    assert sample.ranges_mm[0] == round(reading_mm(50.0, GREY) or 0)
    assert sample.ranges_mm[1:] == (None, None, None)


def _trace(built: BuiltWorld) -> list[tuple[float, ...]]:
    hand = built.hand
    assert isinstance(hand, HandE)
    p = built.world.p
    out = []
    for _ in range(6):
        built.world.settle(0.1)
        row = [*hand.joint_positions_m()]
        for body in [hand.body, *itertools.chain.from_iterable(built.wires.values())]:
            pos, orn = p.getBasePositionAndOrientation(body)
            row += [*pos, *orn]
        out.append(tuple(row))
    return out


def test_the_same_world_and_commands_replay_the_same_trace() -> None:
    scene = _lowered(load_scene("paper002-lifted"), 18.0)
    traces = []
    for _ in range(2):
        with build_world(scene) as built:
            hand = built.hand
            assert isinstance(hand, HandE)
            hand.command(0.0, 30.0, 60.0)
            traces.append(_trace(built))
    assert traces[0] == traces[1]
