"""The control side's kinematic models (graspio.drivers.interfaces.kinematics_*) against the
world's own description of the same hands: over sampled joint states, every link, sensor and pad
frame agrees with pybullet's within 0.1 mm and 0.1 deg (issue 12, G3).

Each world is built once per module from its shipped scene and its joints set directly with
``resetJointState``; pybullet's forward kinematics then gives the links, and the world's own
constants (`bh8280_geometry`, `hande`, `robotiq_2f85`) place the sensors and pads on them, as the
world's plants do. Both sides are compared in the hand's tool frame (where `SimWrist` holds it).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from graspio.drivers.interfaces import (
    BH8280Joints,
    BH8280Kinematics,
    FingerState,
    Frame3,
    HandEKinematics,
    HandState,
    JawOpening,
    Pose,
    Robotiq2F85Kinematics,
    SpreadState,
)
from graspio.drivers.interfaces import kinematics_bh8280 as kb
from graspio.drivers.interfaces.kinematics_hande import taxel_offsets_m
from graspio.emulators.world import bh8280_geometry as bh
from graspio.emulators.world import hande, robotiq_2f85
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.scene import load_scene
from graspio.emulators.world.truth import hand_link_poses, triangle_frame
from hypothesis import given, settings
from hypothesis import strategies as st

MM = 0.1
DEG = 0.1
EXAMPLES = settings(max_examples=60, deadline=None)


def _world(scene: str) -> Iterator[BuiltWorld]:
    built = build_world(load_scene(scene), settle_s=0.0)
    try:
        yield built
    finally:
        built.close()


@pytest.fixture(scope="module")
def barrett() -> Iterator[BuiltWorld]:
    yield from _world("paper000")


@pytest.fixture(scope="module")
def hand_e() -> Iterator[BuiltWorld]:
    yield from _world("paper002-bench")


@pytest.fixture(scope="module")
def gripper() -> Iterator[BuiltWorld]:
    yield from _world("paper003")


def _tool(built: BuiltWorld) -> Frame3:
    assert built.hand is not None
    position, orientation = built.hand.wrist.tool_pose()
    return Frame3.from_quaternion(position, orientation)


def _world_links(built: BuiltWorld) -> dict[str, Frame3]:
    """pybullet's link frames, in the tool frame."""
    to_tool = _tool(built).inverse()
    return {
        name: to_tool @ Frame3.from_quaternion(pos, orn)
        for name, (pos, orn) in hand_link_poses(built).items()
    }


def _angle_deg(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    cos = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.degrees(math.acos(min(max(cos, -1.0), 1.0)))


def _assert_frames(model: dict[str, Frame3], world: dict[str, Frame3]) -> None:
    assert set(model) == set(world)
    for name, frame in model.items():
        assert 1000 * frame.distance_to_m(world[name]) < MM, name
        assert math.degrees(frame.angle_to_rad(world[name])) < DEG, name


def _assert_ray(frame: Frame3, origin: np.ndarray, axis: np.ndarray, name: str) -> None:
    """A sensor frame against a ray (origin, axis in the tool frame)."""
    assert 1000 * math.dist(frame.position_m, tuple(origin)) < MM, name
    assert _angle_deg(frame.z_axis, tuple(axis)) < DEG, name


# -- Frame3 -------------------------------------------------------------------------------------

_angles = st.floats(-math.pi, math.pi)
_coords = st.floats(-1.0, 1.0)


@given(st.tuples(_coords, _coords, _coords), st.tuples(_angles, _angles, _angles))
def test_frame_round_trips(
    position: tuple[float, float, float], rpy: tuple[float, float, float]
) -> None:
    frame = Frame3.from_pose(Pose(position, rpy))
    again = Frame3.from_quaternion(frame.position_m, frame.quaternion_xyzw)
    assert frame.distance_to_m(again) < 1e-12 and frame.angle_to_rad(again) < 1e-6
    identity = frame @ frame.inverse()
    assert (
        math.dist(identity.position_m, (0, 0, 0)) < 1e-12 and identity.angle_to_rad(Frame3()) < 1e-6
    )
    assert math.isclose(math.sqrt(sum(v * v for v in frame.quaternion_xyzw)), 1.0, rel_tol=1e-9)


def test_frame_pose_matches_pybullet_rpy(barrett: BuiltWorld) -> None:
    """`Frame3.from_pose` reads `Pose.rpy_rad` as the world (and `SimArm`) does."""
    p = barrett.world.p
    for rpy in [(0.3, -1.1, 2.0), (math.pi, 0.0, 0.5), (-0.2, 1.4, -3.0)]:
        frame = Frame3.from_pose(Pose((0.0, 0.0, 0.0), rpy))
        world = Frame3.from_quaternion((0, 0, 0), p.getQuaternionFromEuler(rpy))
        assert frame.angle_to_rad(world) < 1e-6


def test_frame_refuses_what_is_not_a_rotation() -> None:
    with pytest.raises(ValueError, match="rotation"):
        Frame3((0, 0, 0), ((1, 0, 0), (0, 1, 0), (0, 0, -1)))  # a reflection
    with pytest.raises(ValueError, match="rotation"):
        Frame3((0, 0, 0), ((2, 0, 0), (0, 1, 0), (0, 0, 1)))
    with pytest.raises(ValueError, match="finite"):
        Frame3((math.nan, 0, 0))
    with pytest.raises(ValueError):
        JawOpening(-1.0)


# -- BH8-280 ------------------------------------------------------------------------------------

_inner = st.floats(0.0, bh.INNER_MAX_RAD)
_outer = st.floats(0.0, bh.OUTER_MAX_RAD)


def _set_barrett(built: BuiltWorld, joints: BH8280Joints) -> None:
    assert built.hand is not None
    p, body = built.world.p, built.hand.body
    for f in bh.FINGERS:
        if f != 3:
            p.resetJointState(body, bh.knuckle_link(f), joints.spread_rad)
        p.resetJointState(body, bh.inner_link(f), joints.inner_rad[f - 1])
        p.resetJointState(body, bh.distal_link(f), joints.outer_rad[f - 1])


@EXAMPLES
@given(
    st.tuples(_inner, _inner, _inner),
    st.tuples(_outer, _outer, _outer),
    st.floats(0.0, bh.SPREAD_MAX_RAD),
)
def test_bh8280_matches_the_world(
    barrett: BuiltWorld,
    inner: tuple[float, float, float],
    outer: tuple[float, float, float],
    spread: float,
) -> None:
    joints = BH8280Joints(inner, outer, spread)
    _set_barrett(barrett, joints)
    model = BH8280Kinematics()
    world_links = _world_links(barrett)
    _assert_frames(dict(model.link_frames(joints)), world_links)

    sensors = model.sensor_frames(joints)
    triangles = model.triangle_frames(joints)
    pads = model.pad_frames(joints)
    to_tool = _tool(barrett).inverse()
    for f in bh.FINGERS:
        distal = world_links[f"F{f}.distal"]
        rotation = np.asarray(distal.rotation)
        origin = np.asarray(distal.position_m)
        for i, (window, axis) in enumerate(zip(bh.SENSOR_ORIGINS_M, bh.SENSOR_AXES, strict=True)):
            _assert_ray(
                sensors[f"F{f}.prox{i + 1}"],
                origin + rotation @ np.asarray(window),
                rotation @ np.asarray(axis),
                f"F{f}.prox{i + 1}",
            )
        # Paper 000's frame S, as the world's truth queries build it.
        c, axes = triangle_frame(barrett, f)
        world_s = to_tool @ Frame3.from_axes(c.tolist(), *(axes[:, i].tolist() for i in range(3)))
        _assert_frames({"S": triangles[f"F{f}"]}, {"S": world_s})
        # The pad: the world's cells (`finger_pad_cell`) span 10..50 mm along the face.
        centre = (0.0, -bh.TIP_OFFSET_M, bh.PAD_START_M + bh.PAD_ROWS * bh.PAD_ROW_M / 2)
        pad = pads[f"F{f}.pad"]
        _assert_ray(pad, origin + rotation @ np.asarray(centre), -rotation[:, 1], f"F{f}.pad")
        assert _angle_deg(pad.axes[1], tuple(rotation[:, 2])) < DEG
    assert pads["palm.pad"].distance_to_m(world_links["base"] @ Frame3.translation(
        (0, 0, bh.PALM_Z_M))) < MM / 1000  # fmt: skip


def test_bh8280_cells_agree_with_the_world_pad() -> None:
    """Cell (row, column) centres in the model's pad frame land in the world's cell of that
    index (`finger_pad_cell`, distal-frame x across and z along)."""
    pad = BH8280Kinematics().pad_frames(BH8280Joints.coupled((0.0, 0.0, 0.0)))["F1.pad"]
    distal = BH8280Kinematics().link_frames(BH8280Joints.coupled((0.0, 0.0, 0.0)))["F1.distal"]
    to_distal = distal.inverse() @ pad
    for row in range(kb.PAD_ROWS):
        for col in range(kb.PAD_COLS):
            x = (col - (kb.PAD_COLS - 1) / 2) * kb.PAD_COL_M
            y = (row - (kb.PAD_ROWS - 1) / 2) * kb.PAD_ROW_M
            dx, _, dz = to_distal.transform_point((x, y, 0.0))
            assert bh.finger_pad_cell(dx, dz) == row * kb.PAD_COLS + col


def test_bh8280_joints_from_the_drivers_snapshot() -> None:
    def finger(inner: float, outer: float) -> FingerState:
        return FingerState(0, inner, None, inner, outer, False, None, None)

    state = HandState(
        0.0,
        (finger(0.5, 0.1), finger(0.6, 0.2), finger(0.7, 0.4)),
        SpreadState(0, 1.25),
        (None, None, None, None),
        None,
    )
    joints = BH8280Joints.from_hand_state(state)
    assert joints == BH8280Joints((0.5, 0.6, 0.7), (0.1, 0.2, 0.4), 1.25)
    assert BH8280Joints.coupled((0.3, 0.6, 0.9)).outer_rad == pytest.approx((0.1, 0.2, 0.3))


# -- Hand-E -------------------------------------------------------------------------------------


@EXAMPLES
@given(st.floats(0.0, 2000 * hande.STROKE_M))
def test_hande_matches_the_world(hand_e: BuiltWorld, opening_mm: float) -> None:
    assert hand_e.hand is not None
    p, body = hand_e.world.p, hand_e.hand.body
    for links in hande.LINKS.values():
        p.resetJointState(body, links.finger, opening_mm / 2000)
    joints = JawOpening(opening_mm)
    model = HandEKinematics()
    world_links = _world_links(hand_e)
    _assert_frames(dict(model.link_frames(joints)), world_links)
    sensors, pads = model.sensor_frames(joints), model.pad_frames(joints)
    for name in hande.FINGERS:
        finger = world_links[f"{name}.finger"]
        rotation, origin = np.asarray(finger.rotation), np.asarray(finger.position_m)
        for ce, (window, axis) in enumerate(hande.TOF_SENSORS_M):
            _assert_ray(
                sensors[f"{name}.tof{ce}"],
                origin + rotation @ np.asarray(window),
                rotation @ np.asarray(axis),
                f"{name}.tof{ce}",
            )
        # The pad face is the pad link's y = 0 plane; taxels as `hande.taxel_points_m`.
        pad_link = world_links[f"{name}.pad"]
        r = np.asarray(pad_link.rotation)
        pad = pads[f"{name}.pad"]
        _assert_ray(pad, np.asarray(pad_link.position_m), -r[:, 1], f"{name}.pad")
        for mine, theirs in zip(taxel_offsets_m(), hande.taxel_points_m(), strict=True):
            world_point = pad_link.transform_point(theirs)
            assert 1000 * math.dist(pad.transform_point(mine), world_point) < MM
    # Pitfall 2.6.7 of the specs: CE0 sits q + 12 mm from the centre plane, 3 mm above the tips.
    ce0 = sensors["left.tof0"].position_m
    assert ce0 == pytest.approx((0.0, opening_mm / 2000 + 0.012, -0.003), abs=1e-9)


# -- 2F-85 --------------------------------------------------------------------------------------


@EXAMPLES
@given(st.floats(0.0, robotiq_2f85.STROKE_MM))
def test_2f85_matches_the_world(gripper: BuiltWorld, opening_mm: float) -> None:
    assert gripper.hand is not None
    p, body = gripper.world.p, gripper.hand.body
    q = robotiq_2f85.GEOMETRY.joint_for_opening(opening_mm)
    for link in (robotiq_2f85.LEFT, robotiq_2f85.RIGHT):
        p.resetJointState(body, link, q)
    joints = JawOpening(opening_mm)
    model = Robotiq2F85Kinematics()
    world_links = _world_links(gripper)
    _assert_frames(dict(model.link_frames(joints)), world_links)
    assert model.sensor_frames(joints) == {}
    pads = model.pad_frames(joints)
    # The pad's centre is on its face, the finger link's origin; the inward normal is the
    # link's +x on the left finger, -x on the right (`GripperGeometry`).
    for name, sign in (("left", 1.0), ("right", -1.0)):
        finger = world_links[f"{name}.finger"]
        normal = sign * np.asarray(finger.rotation)[:, 0]
        _assert_ray(pads[f"{name}.pad"], np.asarray(finger.position_m), normal, f"{name}.pad")
        assert _angle_deg(pads[f"{name}.pad"].axes[1], (0.0, 0.0, 1.0)) < DEG
    gap = math.dist(pads["left.pad"].position_m, pads["right.pad"].position_m)
    assert isinstance(gripper.hand, robotiq_2f85.Robotiq2F85)
    assert 1000 * gap == pytest.approx(gripper.hand.opening_mm(), abs=MM)
