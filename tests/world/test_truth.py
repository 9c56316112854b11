"""World truth (graspio.emulators.world.truth) on the shipped scenes: a fingertip facing a
surface placed at a known paper 000 state, the wires of paper 002's bench, the contacts of the
2F-85's jaws closed on a box, and object poses."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pytest
from graspio.drivers.interfaces import BH8280Joints, BH8280Kinematics, Frame3
from graspio.drivers.interfaces.kinematics_bh8280 import plane_state
from graspio.emulators.world import bh8280_geometry as bh
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.robotiq_2f85 import Robotiq2F85
from graspio.emulators.world.scene import SceneError, load_scene
from graspio.emulators.world.truth import (
    contacts,
    object_pose,
    object_poses,
    surface_pose,
    triangle_frame,
    wire_centreline,
)
from graspio.emulators.world.wires import segment_count

CARD = "cardboard-box"
CARD_HALF_Z_M = 0.060  # its size_mm is (230, 160, 120)


@pytest.fixture(scope="module")
def pretouch() -> Iterator[BuiltWorld]:
    """Paper 000's hand with one big box to stand in for a surface, placed per test."""
    built = build_world(load_scene("paper000"), objects=[CARD], settle_s=0.0)
    try:
        yield built
    finally:
        built.close()


def _place_plane(built: BuiltWorld, finger: int, d_mm: float, x_rot: float, z_rot: float) -> None:
    """Put the box's top face on the plane of state (d, x_rot, z_rot) in finger's frame S
    (paper-reproductions.md §1.2 E: through c + d u, normal normalize(cot z, 1, -cot x))."""
    c, rotation = triangle_frame(built, finger)
    n_s = np.array([1 / math.tan(math.radians(z_rot)), 1.0, -1 / math.tan(math.radians(x_rot))])
    n = rotation @ (n_s / np.linalg.norm(n_s))
    point = c - rotation[:, 1] * d_mm / 1000
    across = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    across /= np.linalg.norm(across)
    box = Frame3.from_axes(
        point - n * CARD_HALF_Z_M, tuple(np.cross(across, n)), tuple(across), tuple(n)
    )
    built.world.p.resetBasePositionAndOrientation(
        built.world.body(CARD), list(box.position_m), list(box.quaternion_xyzw)
    )


@pytest.mark.parametrize(
    ("finger", "state"),
    [
        (3, (10.0, 90.0, 90.0)),
        (1, (20.0, 60.0, 110.0)),
        (2, (30.0, 105.0, 45.0)),
        (3, (5.0, 35.0, 130.0)),
    ],
)
def test_surface_pose_reads_back_a_placed_surface(
    pretouch: BuiltWorld, finger: int, state: tuple[float, float, float]
) -> None:
    _place_plane(pretouch, finger, *state)
    seen = surface_pose(pretouch, finger)
    assert seen is not None and seen.body == CARD
    assert (seen.distance_mm, seen.x_rot_deg, seen.z_rot_deg) == pytest.approx(state, abs=0.02)
    # The control side's frame S and its plane_state give the same state from the same plane.
    assert pretouch.hand is not None
    tool = Frame3.from_quaternion(*pretouch.hand.wrist.tool_pose())
    s_frame = (
        tool
        @ BH8280Kinematics().triangle_frames(BH8280Joints.coupled((0.0, 0.0, 0.0)))[f"F{finger}"]
    )
    ours = plane_state(s_frame, seen.point_m, seen.normal)
    assert ours == pytest.approx(state, abs=0.05)


def test_surface_pose_is_none_with_nothing_in_range(pretouch: BuiltWorld) -> None:
    _place_plane(pretouch, 1, 20.0, 90.0, 90.0)
    assert surface_pose(pretouch, 1, max_range_mm=15.0) is None
    seen = surface_pose(pretouch, 1, max_range_mm=25.0)
    assert seen is not None and seen.distance_mm == pytest.approx(20.0, abs=0.02)
    with pytest.raises(ValueError, match="finger"):
        surface_pose(pretouch, 4)


def test_surface_pose_needs_the_barrett_hand() -> None:
    with (
        build_world(load_scene("paper003"), objects=[], settle_s=0.0) as built,
        pytest.raises(SceneError, match="bh8-280"),
    ):
        surface_pose(built, 1)


def test_wire_centrelines_match_the_bench_scene() -> None:
    scene = load_scene("paper002-bench")
    with build_world(scene) as built:
        for wire in scene.wires:
            line = np.asarray(wire_centreline(built, wire.name))
            n = segment_count(wire)
            assert line.shape == (n, 3)
            along = (np.arange(n) + 0.5) * wire.length_mm / n
            yaw = math.radians(wire.yaw_deg)
            expected = np.column_stack(
                [
                    wire.start_mm[0] + along * math.cos(yaw),
                    wire.start_mm[1] + along * math.sin(yaw),
                    np.full(n, wire.start_mm[2] + wire.diameter_mm / 2),
                ]
            )
            error_mm = np.linalg.norm(1000 * line - expected, axis=1)
            assert error_mm.max() < 0.5, (wire.name, error_mm.max())
        with pytest.raises(KeyError, match="red-wire"):
            wire_centreline(built, "green-wire")


def test_contacts_when_the_jaws_close_on_a_box() -> None:
    scene = load_scene("paper003")
    assert scene.hand is not None
    box = next(o for o in scene.objects if o.name == "o0")  # 50 mm across the grasp axis
    low = dataclasses.replace(
        scene.hand, position_mm=(box.position_mm[0], box.position_mm[1], 65.0)
    )
    with build_world(dataclasses.replace(scene, hand=low), objects=["o0"]) as built:
        assert not contacts(built)  # open above the table, touching nothing
        hand = built.hand
        assert isinstance(hand, Robotiq2F85)
        hand.command(0.0, 60.0)
        built.world.advance_to(built.world.t_s + 1.5)
        touching = contacts(built)
        assert set(touching) == {"left.finger", "right.finger"}
        x_box = box.position_mm[0] / 1000
        for link, side in (("left.finger", -1.0), ("right.finger", 1.0)):
            points = touching[link]
            assert {c.body for c in points} == {"o0"}
            assert sum(c.normal_force_n for c in points) > 5.0
            for c in points:
                assert c.position_m[0] == pytest.approx(x_box + side * 0.025, abs=0.002)
                assert c.normal[0] == pytest.approx(side, abs=0.05)  # from the box out to the pad
        on_box = contacts(built, "o0")
        assert {c.body for c in on_box["base"]} >= {"2f-85", "table"}


def test_object_poses_by_name() -> None:
    scene = load_scene("paper003")
    with build_world(scene, objects=["o0", "o7"]) as built:
        poses = object_poses(built)
        assert set(poses) == {"o0", "o7"}
        for spec in (o for o in scene.objects if o.name in poses):
            pose = poses[spec.name]
            assert 1000 * np.asarray(pose.position_m) == pytest.approx(spec.position_mm, abs=1.0)
            expected = [math.radians(a) for a in spec.rpy_deg]
            assert pose.rpy_rad == pytest.approx(expected, abs=0.01)
            assert object_pose(built, spec.name) == pose
        with pytest.raises(KeyError, match="o3"):
            object_pose(built, "o3")


def test_sensor_centroid_is_the_spec_value() -> None:
    """paper-reproductions.md §1.2 E: c = (0, -9.5, 29.33) mm in the distal frame."""
    centroid = np.mean(np.asarray(bh.SENSOR_ORIGINS_M[:3]), axis=0) * 1000
    assert centroid == pytest.approx((0.0, -9.5, 29.333), abs=0.001)
