"""Every public number of every driver, fed hostile values (tests/support/hostile_values.py):
NaN, infinities, fractions, huge, negative, booleans, strings, integral floats where the wire is
integral, and None where the type hint does not allow it. Each call must raise
`CommandRangeError` and put no byte on the line.

One row per (driver, method, parameter), in tests/support/hostile_rows.py. The devices are the
real emulators on in-process ``graspio://`` ports and the in-process CAN bus, on simulated
time, each wrapped in a stand-in that only counts the bytes (frames) the host sent: the count
before and after a refused call must be equal. VL6180X sits on a recording `I2CBus` stand-in
(its bus is an interface; the bridges are covered by their own rows).
"""

from __future__ import annotations

import inspect
import itertools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import can
import pytest
from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.errors import CommandRangeError, LifecycleError
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.drivers.vl6180x import VL6180X
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.device import ByteDevice
from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.firmware.i2c_bridges import bridge_from_query
from graspio.emulators.firmware.proximity_board import proximity_board
from graspio.emulators.firmware.remodel_proximity import remodel_proximity
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.firmware.tactile_pads import tactile_pads
from graspio.emulators.hosts.can_interface import publish_can, unpublish_can
from graspio.emulators.hosts.inprocess import publish, register_url_scheme, unpublish
from graspio.emulators.plants import NoObjectPlant
from graspio.emulators.sensor_plants import NoSurfacePlant
from hostile_rows import ROWS
from hostile_values import STRATEGY, Row, none_is_a_default, target_of
from hypothesis import HealthCheck, given, settings

START_S = 100.0
_names = itertools.count()


@dataclass
class Counted:
    """A ByteDevice stand-in that counts what the host sent (and forwards it)."""

    inner: ByteDevice
    received: int = 0

    def advance_to(self, now_s: float) -> None:
        self.inner.advance_to(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        self.received += len(data)
        self.inner.receive(data, now_s)

    def read_output(self, now_s: float) -> bytes:
        return self.inner.read_output(now_s)

    def next_event_s(self) -> float | None:
        return self.inner.next_event_s()


class RecordingI2C:
    """An `I2CBus` stand-in answering as a VL6180X at any address would (model id 0xB4)."""

    chip_enable_pins = ("CE0",)

    def __init__(self) -> None:
        self.transfers = 0

    def set_chip_enable(self, pin: str, high: bool) -> None:
        self.transfers += 1

    def write(self, address: int, data: bytes) -> None:
        self.transfers += 1

    def read(self, address: int, count: int) -> bytes:
        self.transfers += 1
        return bytes(count)

    def write_read(self, address: int, data: bytes, count: int) -> bytes:
        self.transfers += 1
        return bytes((0xB4,)) + bytes(count - 1)


@dataclass
class World:
    clock: SimulatedClock
    sent: Callable[[], int]
    device: Any


@pytest.fixture(scope="module")
def world() -> Iterator[dict[str, World]]:
    """Every device open and ready once for the whole module (hypothesis runs many examples)."""
    register_url_scheme()
    published: list[str] = []
    opened: list[Any] = []
    worlds: dict[str, World] = {}

    def serial(
        kind: str,
        device: ByteDevice,
        build: Callable[[str, SimulatedClock], Any],
        *,
        wall_clock: bool = False,
    ) -> None:
        clock = SimulatedClock(START_S)
        counted = Counted(device)
        name = f"hostile-{kind}-{next(_names)}"
        publish(name, counted, clock=None if wall_clock else clock)
        published.append(name)
        driver = build(f"graspio://{name}", clock)
        opened.append(driver)
        worlds[kind] = World(clock, lambda: counted.received, driver)

    def robotiq(url: str, clock: SimulatedClock) -> RobotiqGripper:
        gripper = RobotiqGripper(url, clock=clock)
        gripper.open()
        gripper.activate()
        gripper.move_counts(10)
        return gripper

    def board(cls: type[Any]) -> Callable[[str, SimulatedClock], Any]:
        def build(url: str, clock: SimulatedClock) -> Any:
            driver = cls(url, clock=clock)
            driver.open()
            return driver

        return build

    serial(
        "robotiq",
        robotiq_bus({9: "2F-85"}, plant=NoObjectPlant(), timing="fast", start_s=START_S),
        robotiq,
    )
    serial(
        "proximity", proximity_board(plant=NoSurfacePlant(), start_s=START_S), board(ProximityBoard)
    )
    serial("tactile-pads", tactile_pads(start_s=START_S), board(TactilePads))
    serial("remodel-tactile", remodel_tactile(start_s=START_S), board(RemodelTactileFinger))
    serial("remodel-proximity", remodel_proximity(start_s=START_S), board(RemodelProximityFinger))
    for kind, cls in (("buspirate", BusPirateI2C), ("usb-iss", UsbIssI2C)):
        device, _ = bridge_from_query(kind, {"vl6180x": ["0x29"]})  # type: ignore[arg-type]
        # The bridges' emulators run on the wall clock (bridge_from_query gives no clock).
        serial(kind, device, lambda url, clock, cls=cls: cls(url), wall_clock=True)

    can_clock = SimulatedClock(START_S)
    hand_device = barrett_bus(start_s=START_S, timing="fast")
    frames: list[object] = []

    class CountedCan:
        def advance_to(self, now_s: float) -> None:
            hand_device.advance_to(now_s)

        def receive(self, frame: object, now_s: float) -> None:
            frames.append(frame)
            hand_device.receive(frame, now_s)  # type: ignore[arg-type]

        def read_output(self, now_s: float) -> list[Any]:
            return hand_device.read_output(now_s)

        def next_event_s(self) -> float | None:
            return hand_device.next_event_s()

    can_name = f"hostile-barrett-{next(_names)}"
    publish_can(can_name, CountedCan(), clock=can_clock)  # type: ignore[arg-type]
    bus = can.Bus(interface="graspio", channel=can_name)
    hand = BarrettHand(bus, clock=can_clock, wake_settle_s=0.05)
    hand.open()
    hand.activate()
    worlds["barrett"] = World(can_clock, lambda: len(frames), hand)

    i2c = RecordingI2C()
    worlds["vl6180x"] = World(SimulatedClock(START_S), lambda: i2c.transfers, VL6180X(i2c))
    try:
        yield worlds
    finally:
        for driver in opened:
            driver.close()
        hand.close()
        bus.shutdown()
        unpublish_can(can_name)
        for name in published:
            unpublish(name)


@pytest.mark.parametrize("row", ROWS, ids=[row.id for row in ROWS])
def test_hostile_numbers_are_refused_before_any_byte(row: Row, world: dict[str, World]) -> None:
    here = world[row.driver]

    @settings(
        max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
    )
    @given(value=STRATEGY[row.kind]())
    def check(value: object) -> None:
        before = here.sent()
        with pytest.raises(CommandRangeError) as raised:
            row.run(here.device, value)
        assert here.sent() == before, f"{row.id}({value!r}) sent bytes before refusing"
        assert str(raised.value)  # the message was built (never fails on its own value)

    check()


def test_every_row_names_a_real_parameter() -> None:
    """A row's ``method(parameter)`` is found on its driver, so the None rule below reads the
    real type hint; a parameter not in the signature is only allowed for values inside a
    mapping or tuple (a digit's count, a register, a sensor's address)."""
    inside = {"count", "angle", "v", "values", "address"}
    for row in ROWS:
        function, parameter = target_of(row)
        assert callable(function), row.id
        if parameter not in inspect.signature(function).parameters:
            assert parameter in inside, f"{row.id}: no parameter {parameter!r}"


NONE_ROWS = [row for row in ROWS if not none_is_a_default(row)]


@pytest.mark.parametrize("row", NONE_ROWS, ids=[row.id for row in NONE_ROWS])
def test_none_is_refused_where_it_is_not_a_default(row: Row, world: dict[str, World]) -> None:
    """``tighten(None)`` once tightened to the default force. Where a parameter's type hint
    does not say ``| None`` (None meaning the default), None is refused before any byte."""
    here = world[row.driver]
    before = here.sent()
    with pytest.raises(CommandRangeError, match="None"):
        row.run(here.device, None)
    assert here.sent() == before, f"{row.id}(None) sent bytes before refusing"


def test_the_none_rule_reads_the_type_hints() -> None:
    """The rule that picks NONE_ROWS: tighten's force has no default, move_mm's has one."""
    by_id = {row.id: row for row in ROWS}
    assert not none_is_a_default(by_id["robotiq:tighten(force_n)"])
    assert none_is_a_default(by_id["robotiq:move_mm(force_n)"])
    assert none_is_a_default(by_id["robotiq:wait_for_motion(timeout_s)"])
    assert not none_is_a_default(by_id["barrett:move_counts(count)"])
    assert len(NONE_ROWS) > len(ROWS) // 2


def test_a_refused_configuration_changes_nothing_on_the_host_or_the_board() -> None:
    """configure(finger_mask=1.5) kept 1.5 and sent 12 bytes; configure() on an active board
    stored its values; activate(0) streamed at the default rate. Each is refused and leaves
    the configuration and the line as they were."""
    register_url_scheme()
    clock = SimulatedClock(START_S)
    counted = Counted(proximity_board(plant=NoSurfacePlant(), start_s=START_S))
    name = f"hostile-config-{next(_names)}"
    publish(name, counted, clock=clock)
    try:
        with ProximityBoard(f"graspio://{name}", clock=clock, finger_mask=0x03) as board:
            before = counted.received
            for bad in (1.5, math.nan, 0x08, True):
                with pytest.raises(CommandRangeError):
                    board.configure(finger_mask=bad)
            assert (board.finger_mask, counted.received) == (0x03, before)
            for rate in (0, -1, 1.5, math.inf):
                with pytest.raises(CommandRangeError):
                    board.activate(rate)  # type: ignore[arg-type]
            assert counted.received == before  # not even the configuration went out
            board.activate(50)
            with pytest.raises(LifecycleError):
                board.configure(finger_mask=0x01, emitter_current=10)
            assert (board.finger_mask, board.rate_hz) == (0x03, 50)
            assert board.read().finger_mask == 0x03  # the board streams what it was told
    finally:
        unpublish(name)
