"""The BH8-280 model in the pybullet world: joints and limits, the TorqueSwitch on a fixed object,
fingertip force and pads, proximity rays, the wrist wrench, determinism, and the firmware hook.

Fingers are driven by the firmware's own drive train (`FingerMechanism`) at the reference speed
(the inner link at 2.45 rad/s, MV 200), ticked at 1 kHz beside the 240 Hz world, as the hand
pucks do; the plant's ``follow`` hook carries the mechanism's angles to the world.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from graspio.emulators.barrett_plant import PAD_CELLS, PALM_PAD
from graspio.emulators.firmware.barrett_mechanism import RAD_PER_COUNT, FingerMechanism
from graspio.emulators.firmware.barrett_motor import HandPuck
from graspio.emulators.world.bh8280 import BH8280, build_bh8280
from graspio.emulators.world.bh8280_geometry import (
    HAND_KG,
    INNER_MAX_RAD,
    OUTER_MAX_RAD,
    PAD_CELL_CM2,
    PALM_CELL_CM2,
    SENSOR_ORIGINS_M,
    SPREAD_MAX_RAD,
    distal_link,
    inner_link,
    knuckle_link,
)
from graspio.emulators.world.bh8280_plants import BH8280HandPlant, BH8280ProximityPlant
from graspio.emulators.world.build import build_world
from graspio.emulators.world.engine import World
from graspio.emulators.world.hands import HAND_MODELS, build_hand
from graspio.emulators.world.objects import ObjectSpec, Part, spawn
from graspio.emulators.world.scene import HandSpec, SceneError, load_scene

TICK_S = 0.001
CLOSE_RAD_S = 2.45
"""The inner link's speed at MV 200 (reference timing)."""
MT_NM = 2200 / 20000
"""The driver's default MT cap at IPNM 20000, N m at the motor."""


@pytest.fixture
def world() -> Iterator[World]:
    with World() as w:
        yield w


def _hand(world: World) -> tuple[BH8280, BH8280HandPlant]:
    hand = build_bh8280(world, HandSpec("bh8-280", position_mm=(0, 0, 300)))
    return hand, hand.plant("barrett", {})


def _wall(world: World, size: tuple[float, float, float], at: tuple[float, float, float]) -> int:
    return spawn(world, ObjectSpec("wall", (Part("box", size),), 0.0, position_mm=at, fixed=True))


def _drive(
    world: World,
    plant: BH8280HandPlant,
    mech: FingerMechanism,
    seconds: float,
    rad_s: float = CLOSE_RAD_S,
    *,
    resetting: bool = False,
) -> None:
    """Turn the motor at ``rad_s`` (of inner link; negative opens) for ``seconds``."""
    start = world.t_s
    counts = rad_s * 125 / RAD_PER_COUNT * TICK_S
    for tick in range(round(seconds / TICK_S)):
        mech.move(counts, resetting=resetting)
        plant.follow(mech.finger, mech.inner_rad, mech.outer_rad, MT_NM)
        world.advance_to(start + (tick + 1) * TICK_S)


def _angles(hand: BH8280, finger: int) -> tuple[float, float]:
    drive = hand.drive.fingers[finger]
    return (
        hand.drive.joint(drive.inner.index).position_rad,
        hand.drive.joint(drive.outer.index).position_rad,
    )


def test_the_model_loads_with_its_joints_and_limits(world: World) -> None:
    assert HAND_MODELS["bh8-280"] == "graspio.emulators.world.bh8280:build_bh8280"
    hand = build_hand(world, HandSpec("bh8-280"))
    assert isinstance(hand, BH8280)
    p = world.p
    assert p.getNumJoints(hand.body) == 9
    revolute, fixed = p.JOINT_REVOLUTE, p.JOINT_FIXED
    types = [p.getJointInfo(hand.body, j)[2] for j in range(9)]
    assert types == [revolute] * 6 + [fixed, revolute, revolute]  # F3 does not spread
    assert p.getJointInfo(hand.body, knuckle_link(1))[13] == (0.0, 0.0, 1.0)
    assert p.getJointInfo(hand.body, knuckle_link(2))[13] == (0.0, 0.0, -1.0)  # symmetric
    mass = sum(p.getDynamicsInfo(hand.body, link)[0] for link in range(-1, 9))
    assert mass == pytest.approx(HAND_KG)
    assert pytest.approx(1.238) == HAND_KG
    assert hand.devices() == ("barrett", "proximity")
    assert isinstance(hand.plant("proximity", {}), BH8280ProximityPlant)
    with pytest.raises(SceneError):
        hand.plant("robotiq", {})
    with pytest.raises(SceneError):
        build_hand(world, HandSpec("bh8-280", options={"spread_deg": 30}))
    # The gear couples each outer link to its inner link at 1/3 while the switch is engaged.
    assert all(drive.engaged for drive in hand.drive.fingers.values())
    # Commands past the ends stop at the joint limits: spread 180, inner 140, outer 48 deg.
    plant = hand.plant("barrett", {})
    plant.follow_spread(4.0)
    plant.follow(1, 3.0, 1.0, MT_NM)  # outer: 1/3 of 140 deg plus a breakaway past 48 deg
    world.settle(1.5)
    spread = p.getJointState(hand.body, knuckle_link(1))[0]
    inner, outer = _angles(hand, 1)
    assert spread == pytest.approx(SPREAD_MAX_RAD, abs=0.02)
    assert p.getJointState(hand.body, knuckle_link(2))[0] == pytest.approx(spread, abs=1e-3)
    assert inner == pytest.approx(INNER_MAX_RAD, abs=0.02)
    assert outer == pytest.approx(OUTER_MAX_RAD, abs=0.02)


def test_a_finger_closing_on_a_fixed_object_stops_breaks_away_and_re_engages(
    world: World,
) -> None:
    hand, plant = _hand(world)
    _wall(world, (40, 30, 40), (0, 15, 280))  # in the way of F3's inner link, clear of its tip
    world.settle(0.05)
    mech = FingerMechanism(3, plant)
    drive = hand.drive.fingers[3]
    _drive(world, plant, mech, 0.12)  # 13 deg at 2.45 rad/s take 94 ms
    inner, outer = _angles(hand, 3)
    assert drive.breakaways == 1 and not drive.engaged and drive.lock_rad is not None
    assert mech.broken_away and not mech.touching
    assert math.degrees(inner) == pytest.approx(13.2, abs=1.5)  # where the wall holds it
    assert mech.inner_rad == pytest.approx(inner, abs=math.radians(1.0))  # the firmware agrees
    # The motor now closes only the outer link; the inner link stays where it stopped.
    _drive(world, plant, mech, 0.5)
    inner_later, outer_later = _angles(hand, 3)
    assert inner_later == pytest.approx(inner, abs=math.radians(0.5))
    assert outer_later > outer + math.radians(30)
    assert outer_later == pytest.approx(OUTER_MAX_RAD, abs=math.radians(1.5))
    assert world.p.getContactPoints(hand.body, world.body("wall"), inner_link(3))
    # Opening to the stop re-creates the gear (with the breakaway still in it until HI).
    _drive(world, plant, mech, 0.3, -CLOSE_RAD_S)
    world.settle(0.05)
    drive = hand.drive.fingers[3]  # (a fresh look for the type checker, which narrowed it)
    assert drive.engaged and drive.lock_rad is None and mech.inner_rad == 0.0
    assert _angles(hand, 3)[0] == pytest.approx(0.0, abs=0.01)
    assert _angles(hand, 3)[1] == pytest.approx(mech.outer_rad, abs=math.radians(1.5))
    # HI winds the breakaway out against the stop: the gear's offset follows it back to 0.
    _drive(world, plant, mech, 0.5, -CLOSE_RAD_S, resetting=True)
    world.settle(0.1)
    assert mech.outer_rad == 0.0 and _angles(hand, 3)[1] == pytest.approx(0.0, abs=0.01)


def test_a_fingertip_on_an_object_presses_it_and_its_pad_feels_it(world: World) -> None:
    hand, plant = _hand(world)
    _wall(world, (20, 30, 40), (0, -10, 190))  # in front of F3's fingertip
    world.settle(0.05)
    mech = FingerMechanism(3, plant)
    _drive(world, plant, mech, 0.3)
    assert mech.touching and not mech.broken_away  # stopped by the fingertip, gear engaged
    inner, outer = _angles(hand, 3)
    assert mech.inner_rad == pytest.approx(inner, abs=math.radians(1.5))
    force = plant.fingertip_force_n(3, 0.0)
    # Coupled, the inner motor presses the tip: 1.333 x 10 N x 28 mm over ~110 mm (about 3.4 N).
    assert 2.0 < force < 8.0
    cells = plant.pad_pressure_n_cm2(3, force)
    assert len(cells) == PAD_CELLS and max(cells) > 0
    assert sum(cells) * PAD_CELL_CM2 == pytest.approx(force, rel=0.05)
    assert not any(plant.pad_pressure_n_cm2(1, 0.0)) and not any(
        plant.pad_pressure_n_cm2(PALM_PAD, 0)
    )
    assert plant.outer_contact_rad(3, inner) == pytest.approx(outer)
    assert plant.inner_contact_rad(3) is None
    # The squeeze follows the motor's torque limit (MT): twice the MT, about twice the force.
    plant.follow(3, mech.inner_rad, mech.outer_rad, 2 * MT_NM)
    world.settle(0.1)
    assert plant.fingertip_force_n(3, 0.0) == pytest.approx(2 * force, rel=0.25)


def test_a_weight_on_the_palm_loads_the_palm_pad_and_the_wrist(world: World) -> None:
    hand = build_bh8280(world, HandSpec("bh8-280", position_mm=(0, 0, 300), rpy_deg=(0, 0, 0)))
    plant = hand.plant("barrett", {})
    world.settle(0.1)
    cube = ObjectSpec("weight", (Part("box", (20, 20, 20)),), 0.1, position_mm=(0, 0, 310.5))
    spawn(world, cube)
    world.settle(0.5)
    cells = plant.pad_pressure_n_cm2(PALM_PAD, 0.0)
    loaded = {i for i, c in enumerate(cells) if c > 0}
    # Its corners stand on rows 1 and 2 (7 cells each), columns 2 and 4.
    assert loaded and loaded <= {7, 9, 14, 16}
    assert sum(cells) * PALM_CELL_CM2 == pytest.approx(0.1 * 9.81, rel=0.05)
    fx, fy, fz, *_ = plant.wrench()  # the hand points up: the weight pushes along its -z
    assert (fx, fy, fz) == pytest.approx((0.0, 0.0, -0.981), abs=0.02)
    assert not any(plant.pad_pressure_n_cm2(1, 0.0))


def _sensor_pose(hand: BH8280, finger: int, sensor: int) -> tuple[np.ndarray, np.ndarray]:
    """Sensor ``sensor`` (0..3) of ``finger``: its place and the face normal (world)."""
    state = hand.world.p.getLinkState(hand.body, distal_link(finger), computeForwardKinematics=1)
    rotation = np.asarray(hand.world.p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    origin = np.asarray(state[4]) + rotation @ np.asarray(SENSOR_ORIGINS_M[sensor])
    return origin, rotation @ np.array([0.0, -1.0, 0.0])


def _plate_facing(world: World, origin: np.ndarray, normal: np.ndarray, distance_m: float) -> int:
    """A fixed 120 x 120 x 4 mm plate whose near face is ``distance_m`` along ``normal``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, normal)
    angle = math.acos(float(np.dot(z, normal)))
    axis = axis / np.linalg.norm(axis)
    q = world.p.getQuaternionFromAxisAngle(axis.tolist(), angle)
    centre = origin + normal * (distance_m + 0.002)
    rpy = [math.degrees(a) for a in world.p.getEulerFromQuaternion(q)]
    spec = ObjectSpec(
        "plate", (Part("box", (120, 120, 4)),), 0.0,
        position_mm=tuple(float(v) * 1000 for v in centre),  # type: ignore[arg-type]
        rpy_deg=(rpy[0], rpy[1], rpy[2]), fixed=True, reflectivity=0.18, material="grey card",
    )  # fmt: skip
    return spawn(world, spec)


def test_proximity_rays_read_a_plane_at_a_known_distance(world: World) -> None:
    hand, _ = _hand(world)
    prox = hand.plant("proximity", {"ambient_counts": 7, "timing": "fast"})
    origin, normal = _sensor_pose(hand, 3, 0)
    plate = _plate_facing(world, origin, normal, 0.030)
    world.step()
    rays = prox.rays(world.t_s)
    assert len(rays) == 3 and all(len(f) == 4 for f in rays)
    for sensor in rays[2][:3]:  # the triangle lies in the face: all three read the plane
        assert sensor.distance_mm == pytest.approx(30.0, abs=1.0)
        assert sensor.incidence_rad == pytest.approx(0.0, abs=0.01)
        assert sensor.reflectivity == world.surface_of(plate).reflectivity == 0.18
    tip = rays[2][3]  # on the rounded tip, tilted 45 deg toward it
    behind_face_mm = (SENSOR_ORIGINS_M[3][1] - SENSOR_ORIGINS_M[0][1]) * 1000  # 2.8 mm
    assert tip.distance_mm == pytest.approx((30.0 + behind_face_mm) * math.sqrt(2), abs=1.0)
    assert tip.incidence_rad == pytest.approx(math.pi / 4, abs=0.01)
    assert prox.ambient(world.t_s) == [[7.0] * 4] * 3
    # Beyond max_range_mm nothing is seen.
    short = hand.plant("proximity", {"max_range_mm": 25})
    assert all(r.distance_mm is None for r in short.rays(world.t_s)[2])
    with pytest.raises(SceneError):
        hand.plant("proximity", {"max_range_mm": "far"})


def test_the_wrist_wrench_is_the_load_beyond_the_hands_weight(world: World) -> None:
    hand, plant = _hand(world)
    world.settle(0.2)
    assert np.allclose(plant.wrench(), 0.0, atol=1e-3)  # tared: the weight is taken off
    p = world.p

    def push(t_s: float, dt_s: float) -> None:  # 5 N up (world) at the base's centre of mass
        com = p.getBasePositionAndOrientation(hand.body)[0]
        p.applyExternalForce(hand.body, -1, [0.0, 0.0, 5.0], com, p.WORLD_FRAME)

    world.add_step_hook(push)
    world.settle(0.2)
    fx, fy, fz, tx, ty, tz = plant.wrench()
    # The hand points down (its z is the world's -z): the push reads -5 N along the hand's z.
    assert (fx, fy, fz) == pytest.approx((0.0, 0.0, -5.0), abs=0.05)
    assert (tx, ty, tz) == pytest.approx((0.0, 0.0, 0.0), abs=0.01)


def _trace(steps: int) -> list[tuple[float, ...]]:
    with World() as w:
        hand, plant = _hand(w)
        _wall(w, (40, 30, 40), (0, 15, 280))
        mech = FingerMechanism(3, plant)
        plant.follow_spread(0.3)
        out: list[tuple[float, ...]] = []
        for _ in range(steps):
            _drive(w, plant, mech, 1 / 240)
            states = w.p.getJointStates(hand.body, list(range(9)))
            out.append(tuple(s[0] for s in states) + tuple(plant.wrench()))
        return out


def test_two_fresh_worlds_with_the_same_commands_give_the_same_trace() -> None:
    assert _trace(150) == _trace(150)


class _Follower:
    def __init__(self) -> None:
        self.calls: list[tuple[object, ...]] = []

    def follow(self, *args: object) -> None:
        self.calls.append(args)

    def follow_spread(self, *args: object) -> None:
        self.calls.append(("spread", *args))


def test_the_hand_pucks_tell_a_following_plant_where_the_drive_train_is() -> None:
    plant = _Follower()
    HandPuck(12, plant=plant)  # type: ignore[arg-type]
    HandPuck(14, plant=plant)  # type: ignore[arg-type]
    assert plant.calls == [(2, 0.0, 0.0, 3300 / 20000), ("spread", 0.0)]


def test_the_paper000_scene_builds_with_its_six_surfaces_clear_of_the_hand() -> None:
    with build_world(load_scene("paper000")) as built:
        assert built.hand is not None and built.devices() == ("barrett", "proximity")
        names = {
            "brown-wood-bowl", "beige-plastic-bowl", "black-plastic-box", "blue-plastic-box",
            "cardboard-box", "yellow-box",
        }  # fmt: skip
        assert set(built.objects) == names
        p = built.world.p
        assert not p.getContactPoints(bodyA=built.hand.body)
        for name in ("brown-wood-bowl", "beige-plastic-bowl"):
            (x0, y0, _), (x1, y1, z1) = p.getAABB(built.objects[name])
            rim = x1 - x0
            assert rim == pytest.approx(y1 - y0, abs=0.01) and rim > 0.16  # round, open, flared
            assert z1 < 0.09
        assert built.world.surface_of(built.objects["black-plastic-box"]).reflectivity < 0.1
        prox = built.plant("proximity")
        assert prox.ambient(0.0)[0][0] == 12.0
