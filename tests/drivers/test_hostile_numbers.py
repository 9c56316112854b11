"""Every public number of every driver, fed hostile values: NaN, infinities, fractions, huge,
negative, booleans, strings, and (where the wire is integral) integral floats such as 100.0,
which `graspio.drivers.checks` refuses by rule. Each call must raise `CommandRangeError` and put
no byte on the line.

One row per (driver, method, parameter). The devices are the real emulators on in-process
``graspio://`` ports and the in-process CAN bus, on simulated time, each wrapped in a stand-in
that only counts the bytes (frames) the host sent: the count before and after a refused call
must be equal. VL6180X sits on a recording `I2CBus` stand-in (its bus is an interface; the
bridges are covered by their own rows).
"""

from __future__ import annotations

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
from graspio.drivers.interfaces import HandDigit
from graspio.drivers.modbus_client import ModbusRtuClient
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.drivers.vl6180x import VL6180X, bring_up_sensors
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
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

START_S = 100.0
_names = itertools.count()

NOT_NUMBERS: list[object] = [True, False, "1", b"\x01", 1j, [1]]  # None: the defaults
NON_FINITE = [math.nan, math.inf, -math.inf]
HUGE = [1e300, -1e300, 10**30, -(10**30)]


def hostile_reals() -> st.SearchStrategy[object]:
    """For physical values (s, mm, N, rad): never finite-and-in-range."""
    return st.one_of(st.sampled_from(NOT_NUMBERS + NON_FINITE + HUGE), st.floats(max_value=-1e-6))


def hostile_ints() -> st.SearchStrategy[object]:
    """For values the wire carries as integers: also fractions and integral floats."""
    return st.one_of(
        hostile_reals(),
        st.floats(-1e6, 1e6).filter(lambda x: not x.is_integer()),
        st.integers(-1000, 1000).map(float),  # 100.0: refused by rule (checks.py)
        st.integers(max_value=-1),
        st.integers(min_value=2**32),
    )


def hostile_timeouts() -> st.SearchStrategy[object]:
    return st.one_of(hostile_reals(), st.just(0.0), st.just(0), st.floats(1e6, 1e300))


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


@dataclass(frozen=True)
class Row:
    driver: str
    call: str
    kind: str  # a key of STRATEGY
    run: Callable[[Any, object], object]

    @property
    def id(self) -> str:
        return f"{self.driver}:{self.call}"


F1 = HandDigit.F1
ROWS = [
    # Robotiq (and its Modbus client)
    Row("robotiq", "move_counts(position)", "int", lambda g, v: g.move_counts(v, wait=False)),
    Row("robotiq", "move_counts(speed)", "int", lambda g, v: g.move_counts(20, v, wait=False)),
    Row("robotiq", "move_counts(force)", "int", lambda g, v: g.move_counts(20, 9, v, wait=False)),
    Row(
        "robotiq", "move_counts(timeout_s)", "timeout", lambda g, v: g.move_counts(20, timeout_s=v)
    ),
    Row("robotiq", "move_mm(opening_mm)", "real", lambda g, v: g.move_mm(v, wait=False)),
    Row("robotiq", "move_mm(speed_mm_s)", "real", lambda g, v: g.move_mm(20.0, v, wait=False)),
    Row("robotiq", "move_mm(force_n)", "real", lambda g, v: g.move_mm(20.0, None, v, wait=False)),
    Row("robotiq", "tighten(force_n)", "real", lambda g, v: g.tighten(v)),
    Row("robotiq", "wait_for_motion(timeout_s)", "timeout", lambda g, v: g.wait_for_motion(v)),
    Row("robotiq", "activate(timeout_s)", "timeout", lambda g, v: g.activate(timeout_s=v)),
    Row("robotiq", "recover(timeout_s)", "timeout", lambda g, v: g.recover(timeout_s=v)),
    Row("robotiq", "auto_release(timeout_s)", "timeout", lambda g, v: g.auto_release(timeout_s=v)),
    Row("robotiq", "__init__(slave_id)", "int", lambda g, v: RobotiqGripper("x", slave_id=v)),
    Row("robotiq", "__init__(baudrate)", "int", lambda g, v: RobotiqGripper("x", baudrate=v)),
    Row("robotiq", "__init__(retries)", "int", lambda g, v: RobotiqGripper("x", retries=v)),
    Row(
        "robotiq",
        "__init__(response_timeout_s)",
        "timeout",
        lambda g, v: RobotiqGripper("x", response_timeout_s=v),
    ),
    Row(
        "robotiq",
        "__init__(activation_timeout_s)",
        "timeout",
        lambda g, v: RobotiqGripper("x", activation_timeout_s=v),
    ),
    Row("robotiq", "__init__(speed_mm_s)", "real", lambda g, v: RobotiqGripper("x", speed_mm_s=v)),
    Row("robotiq", "__init__(force_n)", "real", lambda g, v: RobotiqGripper("x", force_n=v)),
    Row(
        "robotiq",
        "client.read_registers(slave_id)",
        "int",
        lambda g, v: g._client.read_registers(v, 0x07D0, 3),
    ),
    Row(
        "robotiq",
        "client.read_registers(address)",
        "int",
        lambda g, v: g._client.read_registers(9, v, 3),
    ),
    Row(
        "robotiq",
        "client.read_registers(count)",
        "int",
        lambda g, v: g._client.read_registers(9, 0x07D0, v),
    ),
    Row(
        "robotiq",
        "client.write_registers(values)",
        "int",
        lambda g, v: g._client.write_registers(9, 0x03E8, (0, v, 0)),
    ),
    Row(
        "robotiq",
        "ModbusRtuClient(response_timeout_s)",
        "timeout",
        lambda g, v: ModbusRtuClient("x", response_timeout_s=v),
    ),
    # Barrett
    Row("barrett", "move_counts(count)", "int", lambda h, v: h.move_counts({F1: v}, wait=False)),
    Row(
        "barrett",
        "move_counts(velocity)",
        "int",
        lambda h, v: h.move_counts({F1: 1000}, velocity=v, wait=False),
    ),
    Row(
        "barrett",
        "move_counts(torque)",
        "int",
        lambda h, v: h.move_counts({F1: 1000}, torque=v, wait=False),
    ),
    Row(
        "barrett",
        "move_counts(timeout_s)",
        "timeout",
        lambda h, v: h.move_counts({F1: 1000}, timeout_s=v),
    ),
    Row("barrett", "move_rad(angle)", "real", lambda h, v: h.move_rad({F1: v}, wait=False)),
    Row(
        "barrett",
        "move_rad(velocity_rad_s)",
        "real",
        lambda h, v: h.move_rad({F1: 0.5}, velocity_rad_s=v, wait=False),
    ),
    Row(
        "barrett",
        "set_velocity_counts(v)",
        "signed-int",
        lambda h, v: h.set_velocity_counts({F1: v}),
    ),
    Row(
        "barrett",
        "set_velocity_counts(limit)",
        "int",
        lambda h, v: h.set_velocity_counts({F1: 10}, limit=v),
    ),
    Row(
        "barrett",
        "set_velocity_rad_s(v)",
        "signed-real",
        lambda h, v: h.set_velocity_rad_s({F1: v}),
    ),
    Row("barrett", "close_digits(velocity)", "int", lambda h, v: h.close_digits(velocity=v)),
    Row("barrett", "open_digits(torque)", "int", lambda h, v: h.open_digits(torque=v)),
    Row(
        "barrett",
        "wait_for_motion(timeout_s)",
        "timeout",
        lambda h, v: h.wait_for_motion(timeout_s=v),
    ),
    Row("barrett", "initialize(timeout_s)", "timeout", lambda h, v: h.initialize(v)),
    Row("barrett", "update(tactile_max_age_s)", "real", lambda h, v: h.update(tactile_max_age_s=v)),
    Row(
        "barrett",
        "__init__(reply_timeout_s)",
        "timeout",
        lambda h, v: BarrettHand(h._link.bus, reply_timeout_s=v),
    ),
    Row(
        "barrett",
        "__init__(torque_limit)",
        "int",
        lambda h, v: BarrettHand(h._link.bus, torque_limit=v),
    ),
    Row(
        "barrett", "__init__(queue_len)", "int", lambda h, v: BarrettHand(h._link.bus, queue_len=v)
    ),
    # Framed boards
    Row("proximity", "configure(finger_mask)", "int", lambda b, v: b.configure(finger_mask=v)),
    Row(
        "proximity",
        "configure(emitter_current)",
        "int",
        lambda b, v: b.configure(emitter_current=v),
    ),
    Row("proximity", "set_finger_mask(mask)", "int", lambda b, v: b.set_finger_mask(v)),
    Row("proximity", "set_emitter_current(value)", "int", lambda b, v: b.set_emitter_current(v)),
    Row("proximity", "activate(rate_hz)", "int", lambda b, v: b.activate(v)),
    Row("proximity", "set_rate(rate_hz)", "int", lambda b, v: b.set_rate(v)),
    Row("proximity", "read(timeout_s)", "real", lambda b, v: b.read(v)),
    Row("proximity", "__init__(rate_hz)", "int", lambda b, v: ProximityBoard("x", rate_hz=v)),
    Row(
        "proximity",
        "__init__(response_timeout_s)",
        "timeout",
        lambda b, v: ProximityBoard("x", response_timeout_s=v),
    ),
    Row(
        "proximity",
        "__init__(queue_frames)",
        "int",
        lambda b, v: ProximityBoard("x", queue_frames=v),
    ),
    Row("tactile-pads", "configure(pads_mask)", "int", lambda b, v: b.configure(pads_mask=v)),
    Row("tactile-pads", "set_pads_mask(mask)", "int", lambda b, v: b.set_pads_mask(v)),
    Row("tactile-pads", "activate(rate_hz)", "int", lambda b, v: b.activate(v)),
    Row(
        "tactile-pads",
        "__init__(idle_abandon_s)",
        "timeout",
        lambda b, v: TactilePads("x", idle_abandon_s=v),
    ),
    # REMODEL
    Row(
        "remodel-tactile",
        "__init__(open_timeout_s)",
        "timeout",
        lambda f, v: RemodelTactileFinger("x", open_timeout_s=v),
    ),
    Row(
        "remodel-tactile",
        "__init__(reply_timeout_s)",
        "timeout",
        lambda f, v: RemodelTactileFinger("x", reply_timeout_s=v),
    ),
    Row(
        "remodel-proximity",
        "__init__(expected_sensors)",
        "int",
        lambda f, v: RemodelProximityFinger("x", expected_sensors=v),
    ),
    Row(
        "remodel-proximity",
        "__init__(baudrate)",
        "int",
        lambda f, v: RemodelProximityFinger("x", baudrate=v),
    ),
    # VL6180X
    Row("vl6180x", "__init__(address)", "int", lambda s, v: VL6180X(s._bus, address=v)),
    Row("vl6180x", "__init__(timeout_s)", "timeout", lambda s, v: VL6180X(s._bus, timeout_s=v)),
    Row("vl6180x", "change_address(new_address)", "int", lambda s, v: s.change_address(v)),
    Row("vl6180x", "start_continuous(period_s)", "real", lambda s, v: s.start_continuous(v)),
    Row("vl6180x", "range_single_shot(timeout_s)", "timeout", lambda s, v: s.range_single_shot(v)),
    Row("vl6180x", "read_register(register)", "int", lambda s, v: s.read_register(v)),
    Row("vl6180x", "write_register(value)", "int", lambda s, v: s.write_register(0x0212, v)),
    Row(
        "vl6180x",
        "bring_up_sensors(address)",
        "int",
        lambda s, v: bring_up_sensors(s._bus, [("CE0", v)]),
    ),
    # I2C bridges
    Row("buspirate", "write(address)", "int", lambda b, v: b.write(v, b"\x00")),
    Row("buspirate", "read(count)", "int", lambda b, v: b.read(0x29, v)),
    Row("buspirate", "write_read(address)", "int", lambda b, v: b.write_read(v, b"\x00", 1)),
    Row("buspirate", "__init__(speed_khz)", "int", lambda b, v: BusPirateI2C("x", speed_khz=v)),
    Row("usb-iss", "write(address)", "int", lambda b, v: b.write(v, b"\x00")),
    Row("usb-iss", "write_read(count)", "int", lambda b, v: b.write_read(0x29, b"\x00", v)),
    Row(
        "usb-iss",
        "__init__(response_timeout_s)",
        "timeout",
        lambda b, v: UsbIssI2C("x", response_timeout_s=v),
    ),
]


def _signed(strategy: st.SearchStrategy[object], top: float) -> st.SearchStrategy[object]:
    """For signed values (V counts/ms, rad/s): a negative number within range is valid."""

    def valid(value: object) -> bool:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        return number and -top <= value <= 0  # type: ignore[operator]

    return strategy.filter(lambda value: not valid(value))


STRATEGY = {
    "int": hostile_ints,
    "real": hostile_reals,
    "timeout": hostile_timeouts,
    "signed-int": lambda: _signed(hostile_ints(), 500),
    "signed-real": lambda: _signed(hostile_reals(), 1e3),
}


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
