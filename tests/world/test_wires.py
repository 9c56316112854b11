"""Wires on the workbench: capsule chains that settle lying on it or lifted on two supports."""

from __future__ import annotations

import math

import numpy as np
import pytest
from graspio.emulators.world.build import build_world, spawn_table
from graspio.emulators.world.engine import World
from graspio.emulators.world.scene import TableSpec, WireSpec, load_scene
from graspio.emulators.world.wires import (
    MIN_SEGMENT_MASS_KG,
    MIN_SEGMENT_RADII,
    segment_count,
    spawn_wire,
)


def _state(world: World, bodies: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(positions mm, linear speeds mm/s) of the segments."""
    p = world.p
    positions = np.array([p.getBasePositionAndOrientation(b)[0] for b in bodies]) * 1000.0
    speeds = np.array([np.linalg.norm(p.getBaseVelocity(b)[0]) for b in bodies]) * 1000.0
    return positions, speeds


def _bench() -> World:
    world = World()
    spawn_table(world, TableSpec(material="white paper", reflectivity=0.9))
    return world


@pytest.mark.parametrize("diameter_mm", [1.5, 2.5])
def test_a_lying_wire_settles_on_the_bench(diameter_mm: float) -> None:
    with _bench() as world:
        spec = WireSpec(
            "w", diameter_mm=diameter_mm, segments=20, start_mm=(-150, 20, 0), yaw_deg=30.0
        )
        bodies = spawn_wire(world, spec)
        assert len(bodies) == 20
        world.settle(1.0)
        positions, speeds = _state(world, bodies)
        assert np.all(np.isfinite(positions))
        assert positions[:, 2] == pytest.approx(diameter_mm / 2, abs=0.2)  # its height: r
        assert speeds.max() < 1.0
        ends = positions[[0, -1], :2]
        heading = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
        assert heading == pytest.approx(
            [math.cos(math.radians(30)), math.sin(math.radians(30))], abs=0.01
        )
        assert world.surface_of(bodies[3]).reflectivity == spec.reflectivity
        assert world.body("w[19]") == bodies[-1]


def test_a_lifted_wire_stays_at_its_height() -> None:
    with _bench() as world:
        spec = WireSpec("w", diameter_mm=2.5, segments=20, lifted_mm=32.0, mass_kg=0.008)
        bodies = spawn_wire(world, spec)
        world.settle(2.0)
        positions, speeds = _state(world, bodies)
        assert positions[len(bodies) // 2, 2] == pytest.approx(32.0, abs=2.0)
        assert positions[:, 2] == pytest.approx(32.0, abs=2.0)
        assert speeds.max() < 1.0
        for j in (0, 1):  # the supports under its ends, their tops under the wire
            aabb = world.p.getAABB(world.body(f"w.support[{j}]"))
            assert aabb[1][2] * 1000 == pytest.approx(32.0 - 1.25, abs=0.01)


def test_wires_of_the_paper_002_scenes() -> None:
    with build_world(load_scene("paper002-bench")) as built:
        assert sorted(built.wires) == ["black-wire", "red-wire", "white-wire"]
        for name, bodies in built.wires.items():
            positions, _ = _state(built.world, bodies)
            radius = next(w.diameter_mm for w in built.scene.wires if w.name == name) / 2
            assert positions[:, 2] == pytest.approx(radius, abs=0.2)
        # The left finger's ToF sensor, 10 mm above the bench, sees the red wire's top.
        distance, reflectivity = built.plant("remodel-proximity").target(0, built.world.t_s)
        assert distance == pytest.approx(10.0 - 2.5, abs=0.3)
        assert reflectivity == 0.3
    with build_world(load_scene("paper002-lifted")) as built:
        positions, _ = _state(built.world, built.wires["red-wire"])
        assert positions[10, 2] == pytest.approx(32.0, abs=2.0)
        distance, _ = built.plant("remodel-proximity").target(0, built.world.t_s)
        assert distance == pytest.approx(45.0 - 32.0 - 1.25, abs=0.3)


def test_a_pushed_wire_does_not_blow_up() -> None:
    # A box dropped across a lying wire, and a lifted wire pressed down and let go.
    with _bench() as world:
        lying = spawn_wire(world, WireSpec("lying", segments=30, start_mm=(-150, 0, 0)))
        lifted = spawn_wire(
            world, WireSpec("lifted", segments=20, start_mm=(-150, 80, 0), lifted_mm=32.0)
        )
        p = world.p
        block = p.createMultiBody(
            0.5,
            p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.02, 0.04, 0.01]),
            basePosition=[0, 0, 0.05],
        )
        for _ in range(240):
            p.applyExternalForce(lifted[10], -1, [0, 0, -0.5], [0, 0, 0], p.LINK_FRAME)
            world.step()
        world.settle(2.0)
        for bodies, height in ((lying, 1.0), (lifted, 32.0)):
            positions, speeds = _state(world, bodies)
            assert np.all(np.isfinite(positions))
            assert np.abs(positions[:, 2] - height).max() < 3.0
            assert np.abs(positions[:, 1] - positions[0, 1]).max() < 5.0
            assert speeds.max() < 5.0
        assert p.getBasePositionAndOrientation(block)[0][2] < 0.02  # it came down on the wire


def test_segments_are_never_shorter_than_five_radii_nor_too_light() -> None:
    assert segment_count(WireSpec("w", length_mm=300, diameter_mm=2, segments=30)) == 30
    thick = WireSpec("w", length_mm=100, diameter_mm=10, segments=30)
    assert segment_count(thick) == 4
    assert 100 / segment_count(thick) >= MIN_SEGMENT_RADII * 5
    with _bench() as world:
        bodies = spawn_wire(world, WireSpec("w", segments=10, mass_kg=0.001))
        assert world.p.getDynamicsInfo(bodies[0], -1)[0] == pytest.approx(MIN_SEGMENT_MASS_KG)


def test_the_same_wires_replay_the_same_trace() -> None:
    traces = []
    for _ in range(2):
        with build_world(load_scene("paper002-bench"), settle_s=0.5) as built:
            bodies = [b for bs in built.wires.values() for b in bs]
            traces.append([built.world.p.getBasePositionAndOrientation(b) for b in bodies])
    assert traces[0] == traces[1]
