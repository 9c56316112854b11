"""The one registry of the device kinds graspio emulates: `KINDS`, name -> `DeviceKind`.

Each entry holds the firmware factory, the one typed option schema (`Option`: name, type, unit,
default, range or choices, help) and the plant the firmware reads: the analytic plant a device
served alone gets from its options, or the world's plant when a world feeds it. The
``graspio://NAME`` query (emulators/catalog.py), ``graspio emulate DEVICE`` (tools/emulate*.py),
a scene's ``[devices.NAME]`` table, the world's device builders (tools/world_devices.py) and the
world bench (tools/bench_world.py) all read it and keep no list or default of their own. A new
device is its codec, driver, firmware, plant, one entry here and its tests.

Firmware is imported only when a device is built, so ``graspio emulate --help`` stays quick.
"""

from __future__ import annotations

from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.emulators.device_options import (
    STANDALONE,
    TIMING,
    Config,
    DeviceKind,
    Option,
    OptionError,
)
from graspio.emulators.registry_sensors import (
    PROXIMITY,
    REMODEL_PROXIMITY,
    REMODEL_TACTILE,
    TACTILE_PADS,
    bridge_kind,
)
from graspio.protocols.errors import CommandRangeError
from graspio.protocols.robotiq import DEFAULT_BAUD, DEFAULT_SLAVE_ID, MODELS, UPDATE_RATE_HZ

__all__ = ["KINDS", "Config", "DeviceKind", "JawQuery", "Option", "OptionError", "kind"]

MODBUS_SLAVE_IDS = (1, 247)
"""Modbus RTU unicast addresses: 0 is broadcast, 248..255 are reserved."""
MAX_BAUD = 12_000_000
"""The fastest UART rate any USB serial adapter graspio knows offers (FT232H: 12 Mbaud)."""


class JawQuery:
    """The Robotiq firmware's jaw query at 200 Hz: each tick asks the plant whether the jaws,
    moving from the present opening (mm) one tick's travel closer, are stopped."""

    def __init__(self, plant: Any, opening_mm: float, speed_mm_s: float, force_n: float) -> None:
        self.plant = plant
        self.opening_mm = opening_mm
        self.travel_mm = speed_mm_s / UPDATE_RATE_HZ
        self.force_n = force_n

    def __call__(self, t_s: float) -> None:
        there = max(self.opening_mm - self.travel_mm, 0.0)
        stop = self.plant.jaw_stop_mm(self.opening_mm, there, self.force_n)
        self.opening_mm = there if stop is None else float(stop)


# -- robotiq ----------------------------------------------------------------------------------


def _robotiq_check(config: Config) -> None:
    ids = config["slave_id"]
    if len(set(ids)) != len(ids):
        given = ", ".join(map(str, ids))
        raise CommandRangeError(f"slave_id: each gripper needs its own id (given {given})")
    stroke = MODELS[config["model"]].stroke_mm
    if config.get("object_mm") is not None and config["object_mm"] > stroke:
        raise CommandRangeError(
            f"object_mm {config['object_mm']:g}: wider than the {config['model']} opens "
            f"({stroke:g} mm)"
        )


def _robotiq(config: Config, plant: Any, timing: str, start_s: float, seed: int) -> ByteDevice:
    from graspio.emulators.firmware.robotiq import robotiq_bus  # noqa: PLC0415

    return robotiq_bus(
        {slave: config["model"] for slave in config["slave_id"]},
        plant=plant,
        timing=timing,
        exceptions=config["exceptions"],
        baud=config["baud"],
        wire_timing=config["wire_timing"],
        start_s=start_s,
    )


def _robotiq_plant(config: Config) -> Any:
    from graspio.emulators.plants import AnalyticGripperPlant, NoObjectPlant  # noqa: PLC0415

    width = config["object_mm"]
    return NoObjectPlant() if width is None else AnalyticGripperPlant(width)


def _gripper_plant() -> type:
    from graspio.emulators.plants import GripperPlant  # noqa: PLC0415

    return GripperPlant


ROBOTIQ = DeviceKind(
    "robotiq",
    "Robotiq 2F-85 / 2F-140 / Hand-E on Modbus RTU",
    (
        Option("model", str, "gripper model", default="2F-85", choices=tuple(sorted(MODELS))),
        Option(
            "slave_id",
            int,
            "a gripper at slave id N; repeat for several on one bus",
            default=(DEFAULT_SLAVE_ID,),
            low=MODBUS_SLAVE_IDS[0],
            high=MODBUS_SLAVE_IDS[1],
            repeat=True,
            what="slave id",
            metavar="N",
        ),
        Option(
            "object_mm",
            float,
            "an object W mm wide held between the jaws (analytic plant; at most the model's "
            "stroke)",
            unit="mm",
            low=0.0,
            scope=STANDALONE,
            what="distance (mm)",
            metavar="W",
        ),
        Option(
            "baud",
            int,
            "line rate for wire timing",
            unit="baud",
            default=DEFAULT_BAUD,
            low=1,
            high=MAX_BAUD,
            what="baud rate",
            metavar="B",
        ),
        Option(
            "wire_timing",
            bool,
            "delay replies as an 8N1 line at the baud rate would",
            default=False,
        ),
        Option(
            "exceptions",
            bool,
            "answer bad requests with Modbus exceptions (the gripper itself stays silent)",
            default=False,
        ),
        TIMING,
    ),
    _robotiq,
    _robotiq_plant,
    _gripper_plant,
    UPDATE_RATE_HZ,
    sample=lambda plant: JawQuery(plant, 85.0, 150.0, 40.0),
    check=_robotiq_check,
    baud=lambda config: int(config["baud"]),
)


# -- barrett ----------------------------------------------------------------------------------


def _barrett(config: Config, plant: Any, timing: str, start_s: float, seed: int) -> ByteDevice:
    from graspio.emulators.firmware.barrett_bus import barrett_bus  # noqa: PLC0415
    from graspio.emulators.hosts.slcan_device import SlcanDevice  # noqa: PLC0415

    bus = barrett_bus(
        firmware=config["firmware"],
        tactile=config["tactile"],
        ft=config["ft"],
        plant=plant,
        timing=timing,
        start_s=start_s,
    )
    return SlcanDevice(bus)  # a CAN bus, served as the SLCAN adapter in front of it


def _hand_plant() -> type:
    from graspio.emulators.barrett_plant import HandPlant  # noqa: PLC0415

    return HandPlant


def _barrett_sample(plant: Any) -> Any:
    def sample(t: float) -> None:
        for pad in (1, 2, 3, 4):
            plant.pad_pressure_n_cm2(pad, 0.0)
        for finger in (0, 1, 2):
            plant.fingertip_force_n(finger, 0.0)
        plant.wrench()

    return sample


BARRETT = DeviceKind(
    "barrett",
    "Barrett BH8-280 hand, tactile pads and F/T sensor, as an SLCAN adapter on a pty",
    (
        Option("firmware", int, "hand pucks' VERS", default=175, choices=(175, 142)),
        Option("tactile", bool, "the four tactile pads on the bus", default=True),
        Option("ft", bool, "the F/T sensor on the bus", default=True),
        TIMING,
    ),
    _barrett,
    lambda config: None,  # the bus's own resting hand
    _hand_plant,
    125.0,  # paper 001's polling
    sample=_barrett_sample,
    url=False,  # CAN: in process it is python-can's graspio interface (hosts.can_interface)
)


KINDS: dict[str, DeviceKind] = {
    entry.name: entry
    for entry in (
        ROBOTIQ,
        BARRETT,
        PROXIMITY,
        TACTILE_PADS,
        REMODEL_TACTILE,
        REMODEL_PROXIMITY,
        bridge_kind("buspirate", "Bus Pirate v3/v4 I2C bridge with VL6180X sensors behind it"),
        bridge_kind("usb-iss", "Devantech USB-ISS I2C bridge with VL6180X sensors behind it"),
    )
}
"""Every device kind, in the order ``graspio emulate --help`` lists them."""


def kind(name: str) -> DeviceKind:
    """The kind ``name``; an unknown name is an `OptionError` listing the known kinds."""
    found = KINDS.get(name)
    if found is None:
        raise OptionError(f"no device kind {name!r}; known: {', '.join(KINDS)}")
    return found
