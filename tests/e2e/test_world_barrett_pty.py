"""End to end: paper 000's world (a BH8-280 over its six test surfaces) behind the real drivers.

The Barrett bus is served as SLCAN on one pty and the fingertip proximity board on another, both
fed by one pybullet world and served by one `PtyGroup` whose ``tick`` steps the world in real
time (`RealtimeStepper`), so every pybullet call happens on the group's thread; the test reaches
the world only through `RealtimeStepper.call`. The driver opens the hand through python-can's own
slcan adapter, as it would a USB-CAN adapter. Fast timing profile (wake and HI ten times quicker)
except for the closing move itself, which runs at MV 20 (the reference MV 200 under the fast
profile's 10x): at 240 Hz a finger ten times faster than the real hand would sink into what it
meets before the world sees it stop.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, TypeVar

import can
import numpy as np
import pytest
from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.interfaces import HandDigit
from graspio.drivers.proximity_board import ProximityBoard
from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.firmware.barrett_motor import SG_REST
from graspio.emulators.firmware.proximity_board import proximity_board
from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost
from graspio.emulators.hosts.slcan_device import SlcanDevice
from graspio.emulators.world.bh8280 import BH8280
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.realtime import RealtimeStepper
from graspio.emulators.world.scene import load_scene

pytestmark = pytest.mark.slow

T = TypeVar("T")
LOWERED_PALM_M = 0.120
"""40 mm above the yellow box: F1 and F2 (spread 90 deg) 4 mm off its long sides."""


@dataclass
class Served:
    built: BuiltWorld
    hand: BH8280
    stepper: RealtimeStepper
    barrett_path: str
    proximity_path: str

    def call(self, fn: Callable[[], T]) -> T:
        return self.stepper.call(fn)


@pytest.fixture
def served() -> Iterator[Served]:
    with contextlib.ExitStack() as stack:
        built = stack.enter_context(build_world(load_scene("paper000"), start_s=time.monotonic()))
        assert isinstance(built.hand, BH8280)
        now = time.monotonic()
        bus = barrett_bus(timing="fast", plant=built.plant("barrett"), start_s=now)
        board = proximity_board(plant=built.plant("proximity"), timing="fast", start_s=now)
        # Held to the world's time and advanced before each physics step, as the daemon does.
        stepper = RealtimeStepper(built.world)
        barrett_host = stack.enter_context(PtyHost(stepper.sync(SlcanDevice(bus))))
        proximity_host = stack.enter_context(PtyHost(stepper.sync(board)))
        group = stack.enter_context(PtyGroup([barrett_host, proximity_host], tick=stepper.tick))
        stepper.wake = group.wake
        group.start()
        yield Served(built, built.hand, stepper, barrett_host.path, proximity_host.path)


@pytest.fixture
def slcan(served: Served) -> Iterator[can.BusABC]:
    bus = can.Bus(
        interface="slcan", channel=served.barrett_path, bitrate=1_000_000, sleep_after_open=0
    )
    try:
        yield bus
    finally:
        bus.shutdown()


def _lower_the_hand(served: Served) -> None:
    wrist = served.hand.wrist

    def start() -> float:
        (x, y, _), q = wrist.tool_pose()
        return wrist.move_to(
            (x, y, LOWERED_PALM_M), q, speed_m_s=0.2, angular_speed_rad_s=1.0, accel_m_s2=1.0
        )

    duration = served.call(start)
    deadline = time.monotonic() + duration + 5.0
    while served.call(lambda: wrist.moving):
        assert time.monotonic() < deadline, "the wrist never finished its move"
        time.sleep(0.02)


def _inner_rad(served: Served, finger: int) -> float:
    """Finger ``finger``'s inner-link angle in the world (rad)."""
    drive = served.hand.drive
    index = drive.fingers[finger].inner.index
    return served.call(lambda: drive.joint(index).position_rad)


def _world_rays(served: Served) -> list[list[Any]]:
    plant = served.built.plant("proximity")
    return served.call(lambda: [list(f) for f in plant.rays(served.built.world.t_s)])


def test_the_driver_closes_a_finger_on_the_yellow_box_and_feels_it(
    served: Served, slcan: can.BusABC
) -> None:
    hand = BarrettHand(slcan, wake_settle_s=0.05)
    hand.open()
    hand.activate()
    moved = hand.move_rad({HandDigit.SPREAD: math.pi / 2}, hold=True)
    assert moved is not None and moved.spread.position_rad == pytest.approx(math.pi / 2, abs=1e-3)
    _lower_the_hand(served)
    hand.tare_wrench()

    # The proximity board sees the box's sides from F1's and F2's fingertips.
    rays = _world_rays(served)
    near = [(f, s) for f in range(3) for s in range(4) if (rays[f][s].distance_mm or 99) < 30]
    empty = [(f, s) for f in range(3) for s in range(4) if rays[f][s].distance_mm is None]
    assert (0, 3) in near and (1, 3) in near  # the tilted sensors, 6.5 mm from the box
    with ProximityBoard(served.proximity_path) as board:
        board.activate(rate_hz=100)
        samples = [board.read() for _ in range(10)]
    primaries = np.mean([[f.primaries for f in s.fingers] for s in samples], axis=0)
    for f, s in near:
        assert primaries[f][s] > 50, (f, s, rays[f][s])
    for f, s in empty:
        assert abs(primaries[f][s]) < 10, (f, s)

    # Close F1 and F2 on the box's two long sides at the real hand's speed: they stop there.
    state = hand.close_digits([HandDigit.F1, HandDigit.F2], velocity=20)
    assert state is not None
    time.sleep(0.1)  # a pad set read now was acquired after the contact
    state = hand.update(tactile_max_age_s=0.02)
    for finger in (1, 2):
        seen = state.fingers[finger - 1]
        inner_world = _inner_rad(served, finger)
        print(
            f"F{finger}: {math.degrees(seen.inner_link_rad):.1f} deg, the world "
            f"{math.degrees(inner_world):.1f} deg, SG {seen.strain_raw}"
        )
        assert 0.05 < seen.inner_link_rad < 0.3  # about 5 deg, far short of 140 deg closed
        assert seen.inner_link_rad == pytest.approx(inner_world, abs=math.radians(1.5))
        assert not seen.broken_away and seen.position_rad < 0.3
        assert seen.strain_raw is not None and seen.strain_raw > SG_REST + 100  # over 1 N
        pad = state.tactile[finger - 1]
        assert pad is not None and max(pad.pressures_n_cm2) > 1.0
    assert state.fingers[2].strain_raw == pytest.approx(SG_REST, abs=5)  # F3 touches nothing
    for untouched in state.tactile[2:]:
        assert untouched is not None and max(untouched.pressures_n_cm2) == 0.0
    assert state.wrench is not None
    hand.close()
    assert hand.bus_stats.overflows == 0
