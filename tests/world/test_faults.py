"""Physics blow-ups are told apart from grasp outcomes (emulators/world/faults.py)."""

from __future__ import annotations

import math

import pytest
from graspio.emulators.world.build import FLOOR_Z_M, BuiltWorld, build_world
from graspio.emulators.world.faults import BlowUpWatch
from graspio.emulators.world.scene import load_scene


@pytest.fixture
def box() -> BuiltWorld:
    built = build_world(load_scene("paper003"), objects=["o0"])
    yield built  # type: ignore[misc]
    built.close()


def test_a_box_at_rest_or_falling_is_no_fault(box: BuiltWorld) -> None:
    world = box.world
    watch = BlowUpWatch(world, {"o0": box.objects["o0"]}, floor_z_m=FLOOR_Z_M)
    world.advance_to(world.t_s + 0.5)
    assert watch.check() is None
    # Dropped from 2 m: fast, but straight down, as gravity makes it.
    p = world.p
    _, orn = p.getBasePositionAndOrientation(box.objects["o0"])
    p.resetBasePositionAndOrientation(box.objects["o0"], [1.5, 1.5, 2.0], orn)
    world.advance_to(world.t_s + 0.5)
    assert watch.check() is None
    assert watch.max_horizontal_speed_m_s < 0.1


def test_a_box_thrown_sideways_is_a_world_fault(box: BuiltWorld) -> None:
    world = box.world
    watch = BlowUpWatch(world, {"o0": box.objects["o0"]}, floor_z_m=FLOOR_Z_M)
    world.p.resetBaseVelocity(box.objects["o0"], [1.5, -1.0, 0.5], [0, 0, 0])
    world.advance_to(world.t_s + 0.1)
    fault = watch.fault
    assert fault is not None and fault.body == "o0"
    assert "m/s sideways" in fault.what and "world fault" in str(fault)
    first = fault.t_s
    world.advance_to(world.t_s + 0.5)
    assert watch.fault is not None and watch.fault.t_s == first  # the first one is kept


def test_a_box_under_the_floor_or_out_of_the_room_is_a_world_fault(box: BuiltWorld) -> None:
    p = box.world.p
    body = box.objects["o0"]
    _, orn = p.getBasePositionAndOrientation(body)
    watch = BlowUpWatch(box.world, {"o0": body}, floor_z_m=FLOOR_Z_M)
    p.resetBasePositionAndOrientation(body, [0, 0, FLOOR_Z_M - 0.5], orn)
    fault = watch.check()
    assert fault is not None and "under the floor" in fault.what
    other = BlowUpWatch(box.world, {"o0": body}, floor_z_m=FLOOR_Z_M)
    p.resetBasePositionAndOrientation(body, [9.0, 0, 0], orn)
    fault = other.check()
    assert fault is not None and "outside the room" in fault.what


def test_the_bound_must_be_finite_and_positive(box: BuiltWorld) -> None:
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="max_speed_m_s"):
            BlowUpWatch(box.world, {}, floor_z_m=FLOOR_Z_M, max_speed_m_s=bad)
