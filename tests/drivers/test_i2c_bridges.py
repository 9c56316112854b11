"""BusPirateI2C and UsbIssI2C in lock-step: each driver on a ``graspio://`` port, the bridge
emulator and its VL6180X chips on one `SimulatedClock` (no sleeping, deterministic)."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import pytest
from graspio.drivers.errors import CommandRangeError, DeviceTimeoutError, I2CNackError
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.interfaces import I2CBus
from graspio.drivers.vl6180x import VL6180X, bring_up_sensors
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.firmware.buspirate import Mode
from graspio.emulators.firmware.i2c_bridges import Bridge, bridge_with_sensors, sensor_chips
from graspio.emulators.firmware.usb_iss import UsbIssBridge
from graspio.emulators.hosts.inprocess import publish, register_url_scheme, unpublish
from graspio.emulators.range_plant import WHITE, FixedTargetPlant
from graspio.protocols.vl6180x import RangeStatus

_names = itertools.count()


def h(text: str) -> bytes:
    return bytes.fromhex(text)


@dataclass
class Tap:
    """A bridge as the port sees it, keeping what the driver sent; ``mute`` drops answers."""

    bridge: Bridge
    sent: bytearray = field(default_factory=bytearray)
    mute: bool = False

    def advance_to(self, now_s: float) -> None:
        self.bridge.advance_to(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        self.sent += data
        self.bridge.receive(data, now_s)

    def read_output(self, now_s: float) -> bytes:
        out = self.bridge.read_output(now_s)
        return b"" if self.mute else out

    def next_event_s(self) -> float | None:
        return self.bridge.next_event_s()

    def take(self) -> bytes:
        data = bytes(self.sent)
        self.sent.clear()
        return data


@dataclass
class Rig:
    url: str
    clock: SimulatedClock
    tap: Tap

    @property
    def bridge(self) -> Bridge:
        return self.tap.bridge


MakeRig = Callable[..., Rig]


@pytest.fixture
def make_rig() -> Iterator[MakeRig]:
    register_url_scheme()
    names: list[str] = []

    def make(kind: str, sensors: list[tuple[int, str | None]] | None = None, **kw: object) -> Rig:
        clock = SimulatedClock(100.0)
        plant = kw.pop("plant", FixedTargetPlant({0: (40.0, WHITE), 1: (80.0, WHITE)}))
        bridge = bridge_with_sensors(
            kind,  # type: ignore[arg-type]
            sensors or [(0x29, None)],
            plant=plant,  # type: ignore[arg-type]
            start_s=clock.now(),
            **kw,  # type: ignore[arg-type]
        )
        tap = Tap(bridge)
        name = f"bridge-test-{next(_names)}"
        publish(name, tap, clock=clock)
        names.append(name)
        return Rig(f"graspio://{name}", clock, tap)

    yield make
    for name in names:
        unpublish(name)


def open_bus(kind: str, rig: Rig) -> BusPirateI2C | UsbIssI2C:
    if kind == "buspirate":
        return BusPirateI2C(rig.url, clock=rig.clock)
    return UsbIssI2C(rig.url, clock=rig.clock)


KINDS = ["buspirate", "usb-iss"]


# -- the handshakes, as bytes -------------------------------------------------------------------


def test_bus_pirate_handshake_bytes(make_rig: MakeRig) -> None:
    rig = make_rig("buspirate")
    with BusPirateI2C(rig.url, clock=rig.clock, speed_khz=400) as bus:
        assert rig.tap.take() == bytes(20) + h("02 4F 63")  # 20x 00, I2C, peripherals, speed
        assert (rig.bridge.mode, rig.bridge.speed_khz) == (Mode.I2C, 400)
        assert isinstance(bus, I2CBus) and bus.chip_enable_pins == ("AUX", "CS")
    assert rig.tap.take() == h("00 0F")  # close: to BBIO, then reset to the terminal
    assert rig.bridge.mode == Mode.TERMINAL


@pytest.mark.parametrize("state", ["bbio", "i2c", "sniffer", "bulk write"])
def test_bus_pirate_handshake_from_any_mode(make_rig: MakeRig, state: str) -> None:
    rig = make_rig("buspirate")
    prefix = {"bbio": bytes(20), "i2c": bytes(20) + h("02"), "sniffer": bytes(20) + h("02 0F"),
              "bulk write": bytes(20) + h("02 02 1F 52")}[state]  # fmt: skip
    rig.tap.receive(prefix, rig.clock.now())
    with BusPirateI2C(rig.url, clock=rig.clock) as bus:
        assert bus.write_read(0x29, h("00 00"), 1) == h("B4")


def test_usb_iss_handshake_bytes(make_rig: MakeRig) -> None:
    rig = make_rig("usb-iss")
    with UsbIssI2C(rig.url, clock=rig.clock, speed_khz=400) as bus:
        assert rig.tap.take() == h("5A 01 5A 02 70 05")  # version; I2C 400 kHz, IO1/IO2 high
        assert bus.firmware == 7 and bus.chip_enable_pins == ("IO1", "IO2")
        assert isinstance(bus, I2CBus)
    assert rig.tap.take() == h("5A 02 70 0A")  # close: IO1 and IO2 released (inputs)


# -- transfers, as bytes ------------------------------------------------------------------------


def test_bus_pirate_write_read_is_two_transactions(make_rig: MakeRig) -> None:
    rig = make_rig("buspirate")
    with BusPirateI2C(rig.url, clock=rig.clock) as bus:
        rig.tap.take()
        assert bus.write_read(0x29, h("00 00"), 1) == h("B4")
        # START, bulk write 52 00 00, STOP; then 0x08 with 53, reading 1
        assert rig.tap.take() == h("02 12 52 00 00 03 08 00 01 00 01 53")
        bus.write(0x29, h("00 16 00"))
        assert rig.tap.take() == h("02 13 52 00 16 00 03")
        assert bus.read(0x29, 2) == h("00 00")  # 0x017, 0x018 (auto-increment)
        assert rig.tap.take() == h("08 00 01 00 02 53")


def test_usb_iss_transfers(make_rig: MakeRig) -> None:
    rig = make_rig("usb-iss")
    with UsbIssI2C(rig.url, clock=rig.clock) as bus:
        rig.tap.take()
        bus.write(0x29, h("00 18 01"))  # 2-byte index + data: I2C_AD2
        assert rig.tap.take() == h("56 52 00 18 01 01")
        bus.write(0x29, h("00 62"))  # the index alone: I2C_AD0
        assert rig.tap.take() == h("54 52 02 00 62")
        assert bus.write_read(0x29, h("00 00"), 1) == h("B4")
        assert rig.tap.take() == h("57 01 32 52 00 00 02 30 53 04 20 03")
        assert len(bus.read(0x29, 3)) == 3
        assert rig.tap.take() == h("57 01 30 53 21 04 20 03")


@pytest.mark.parametrize("kind", KINDS)
def test_nack_for_an_absent_address(make_rig: MakeRig, kind: str) -> None:
    rig = make_rig(kind)
    with open_bus(kind, rig) as bus:
        for call in (
            lambda: bus.write(0x2A, h("00 00 01")),
            lambda: bus.read(0x2A, 1),
            lambda: bus.write_read(0x2A, h("00 00"), 1),
            lambda: bus.write(0x2A, b""),
        ):
            with pytest.raises(I2CNackError) as caught:
                call()
            assert caught.value.address == 0x2A and caught.value.code == 0
        assert bus.write_read(0x29, h("00 00"), 1) == h("B4")  # the bus is free again


@pytest.mark.parametrize("kind", KINDS)
def test_refused_arguments_send_nothing(make_rig: MakeRig, kind: str) -> None:
    rig = make_rig(kind)
    with open_bus(kind, rig) as bus:
        rig.tap.take()
        with pytest.raises(CommandRangeError):
            bus.set_chip_enable("IO7", True)
        with pytest.raises(CommandRangeError):
            bus.read(0x80, 1)
        assert rig.tap.take() == b""
    with pytest.raises(CommandRangeError):
        BusPirateI2C(rig.url, clock=rig.clock, speed_khz=1000)


# -- the VL6180X driver through each bridge -----------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_vl6180x_single_shot(make_rig: MakeRig, kind: str) -> None:
    rig = make_rig(kind)
    with open_bus(kind, rig) as bus:
        sensor = VL6180X(bus, clock=rig.clock)
        assert sensor.init() is True
        reading = sensor.range_single_shot()
        assert reading.status is RangeStatus.NO_ERROR
        assert reading.range_mm is not None and 38 <= reading.range_mm <= 43


@pytest.mark.parametrize(
    ("kind", "pins"), [("buspirate", ("AUX", "CS")), ("usb-iss", ("IO1", "IO2"))]
)
def test_chip_enables_give_two_sensors_their_addresses(
    make_rig: MakeRig, kind: str, pins: tuple[str, str]
) -> None:
    rig = make_rig(kind, [(0x30, pins[0]), (0x31, pins[1])])
    with open_bus(kind, rig) as bus:
        sensors = bring_up_sensors(bus, [(pins[0], 0x30), (pins[1], 0x31)], rig.clock)
        assert [c.address for c in sensor_chips(rig.bridge)] == [0x30, 0x31]
        near, far = (s.range_single_shot().range_mm for s in sensors)
        assert near is not None and far is not None and 38 <= near <= 43 and 78 <= far <= 83
        with pytest.raises(I2CNackError):
            bus.read(0x29, 1)  # nobody is left at the default address
        bus.set_chip_enable(pins[0], False)
        with pytest.raises(I2CNackError):
            sensors[0].model_id()
        bus.set_chip_enable(pins[0], True)
        rig.clock.sleep(0.002)
        assert VL6180X(bus, clock=rig.clock).model_id() == 0xB4  # reset to 0x29


# -- failures -----------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_a_silent_bridge_times_out_within_its_bound(make_rig: MakeRig, kind: str) -> None:
    rig = make_rig(kind)
    rig.tap.mute = True
    start = rig.clock.now()
    bus = open_bus(kind, rig)
    assert rig.clock.now() == start  # the constructor does no I/O
    with pytest.raises(DeviceTimeoutError):
        bus.open()
    assert rig.clock.now() - start < 1.0


@pytest.mark.parametrize("kind", KINDS)
def test_after_a_timeout_the_next_call_resynchronises(make_rig: MakeRig, kind: str) -> None:
    rig = make_rig(kind)
    with open_bus(kind, rig) as bus:
        rig.tap.mute = True
        start = rig.clock.now()
        with pytest.raises(DeviceTimeoutError):
            bus.write_read(0x29, h("00 00"), 1)
        assert rig.clock.now() - start < 0.5
        rig.tap.mute = False
        assert bus.write_read(0x29, h("00 00"), 1) == h("B4")


def test_usb_iss_mid_command_garbage_is_outwaited(make_rig: MakeRig) -> None:
    rig = make_rig("usb-iss")
    rig.tap.receive(h("56 53 00"), rig.clock.now())  # a partial command the module holds
    with UsbIssI2C(rig.url, clock=rig.clock) as bus:
        assert bus.write_read(0x29, h("00 00"), 1) == h("B4")
        assert isinstance(rig.bridge, UsbIssBridge) and rig.bridge.speed_khz == 100
