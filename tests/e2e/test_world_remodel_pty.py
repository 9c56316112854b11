"""End to end: paper 002 worlds behind the REMODEL fingers (and the Robotiq) on real ptys.

The world is stepped in real time on the pty loop's thread (`PtyGroup(..., tick=
RealtimeStepper(world).tick)`, world time = ``time.monotonic``), so every pybullet call happens
there; the drivers read through pyserial on the wall clock. The REMODEL boards run their fast
profile. The Robotiq runs its reference profile: its fast one moves the jaws ten times faster
(200 to 1500 mm/s), which no real Hand-E does. Time bounds are generous "it answered" limits.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from contextlib import ExitStack

import numpy as np
import pytest
from graspio.drivers.interfaces import MoveOutcome
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.emulators.device import ByteDevice
from graspio.emulators.firmware.remodel_proximity import remodel_proximity
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost
from graspio.emulators.range_plant import reading_mm
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.realtime import RealtimeStepper
from graspio.emulators.world.scene import Scene, load_scene

pytestmark = pytest.mark.slow


@pytest.fixture
def stack() -> Iterator[ExitStack]:
    with ExitStack() as s:
        yield s


def _serve(stack: ExitStack, built: BuiltWorld, devices: list[ByteDevice]) -> list[str]:
    """Serve ``devices`` on ptys beside the world; returns their paths."""
    # Held to the world's time and advanced before each physics step, as the daemon does.
    stepper = RealtimeStepper(built.world)
    hosts = [stack.enter_context(PtyHost(stepper.sync(device))) for device in devices]
    group = stack.enter_context(PtyGroup(hosts, tick=stepper.tick))
    group.start()
    return [host.path for host in hosts]


def _lowered(scene: Scene, z_mm: float) -> Scene:
    assert scene.hand is not None
    return dataclasses.replace(
        scene, hand=dataclasses.replace(scene.hand, position_mm=(0.0, 0.0, z_mm))
    )


def test_the_proximity_finger_sees_the_lifted_wire(stack: ExitStack) -> None:
    built = stack.enter_context(
        build_world(load_scene("paper002-lifted"), start_s=time.monotonic())
    )
    plant = built.plant("remodel-proximity")
    expected = plant.targets()  # read before the loop thread owns the world
    distance, reflectivity = expected[0]
    assert distance is not None and distance == pytest.approx(11.75, abs=0.3)
    board = remodel_proximity(plant=plant, timing="fast", start_s=time.monotonic(), noise_mm=0.0)
    (path,) = _serve(stack, built, [board])
    with RemodelProximityFinger(path, reply_timeout_s=0.5) as finger:
        assert (finger.board_id, finger.sensor_count) == ("P001", 4)
        samples = [finger.poll() for _ in range(5)]
    want = reading_mm(distance, reflectivity)
    assert want is not None
    for sample in samples:
        wire = sample.ranges_mm[0]
        assert wire is not None and abs(wire - want) <= 1.0  # the wire, not the bench at 45
        assert sample.ranges_mm[1:] == (None, None, None)  # nothing behind or beside


def test_a_close_on_the_lifted_wire_presses_the_tactile_pad(stack: ExitStack) -> None:
    # The pads straddle the wire (32 mm up, the tips at 18 mm); the Robotiq closes on it.
    built = stack.enter_context(
        build_world(_lowered(load_scene("paper002-lifted"), 18.0), start_s=time.monotonic())
    )
    now = time.monotonic()
    gripper_bus = robotiq_bus({9: "Hand-E"}, plant=built.plant("robotiq"), start_s=now)
    board = remodel_tactile(
        plant=built.plant("remodel-tactile"), timing="fast", start_s=now, noise_counts=0.0
    )
    robotiq_path, tactile_path = _serve(stack, built, [gripper_bus, board])
    with (
        RemodelTactileFinger(tactile_path, reply_timeout_s=0.5) as finger,
        RobotiqGripper(robotiq_path, model="Hand-E") as gripper,
    ):
        rest = finger.poll().taxels
        assert (rest == 3000).all()
        gripper.activate()
        result = gripper.close_jaws(speed_mm_s=50.0, force_n=20.0)
        assert result is not None and result.outcome is MoveOutcome.OBJECT_CLOSING
        assert result.position_mm == pytest.approx(2.5, abs=1.0)
        deadline = time.monotonic() + 3.0
        pressed = finger.poll().taxels
        while not (pressed[2] < 3000).all() and time.monotonic() < deadline:
            time.sleep(0.05)
            pressed = finger.poll().taxels
    assert (pressed[2] < 3000).all()  # the wire lies across the middle row
    assert (pressed[[0, 1, 3, 4]] == 3000).all()
    assert np.argmin(pressed.min(axis=1)) == 2
