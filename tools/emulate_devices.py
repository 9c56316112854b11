"""The devices ``graspio emulate`` serves, built from its parsed options (tools/emulate.py,
tools/emulate_sensors.py), and the request log ``-v`` turns on.

Kept apart from the parsers so that ``graspio emulate --help`` and a refused option import no
firmware.
"""

from __future__ import annotations

import argparse
import logging
import time
from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.firmware.i2c_bridges import bridge_with_sensors, parse_sensor_option
from graspio.emulators.firmware.proximity_board import proximity_board
from graspio.emulators.firmware.remodel_proximity import remodel_proximity
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.firmware.tactile_pads import tactile_pads
from graspio.emulators.hosts.slcan_device import SlcanDevice
from graspio.emulators.plants import AnalyticGripperPlant, GripperPlant, NoObjectPlant
from graspio.emulators.range_plant import FixedTargetPlant, NoTargetPlant, RangePlant
from graspio.emulators.remodel_plants import NoContactTaxelPlant, TaxelPlant, UniformPressurePlant
from graspio.emulators.sensor_plants import (
    ContactPlant,
    NoContactPlant,
    NoSurfacePlant,
    PatchContactPlant,
    PlanePlant,
    ProximityPlant,
)

GREY = 0.18
wire_log = logging.getLogger("graspio.emulate.wire")


class LoggedDevice:
    """``device`` with every chunk received and sent logged at debug level (``graspio -v``);
    anything else the host asks of the device is passed through."""

    def __init__(self, device: ByteDevice) -> None:
        self._device = device

    def advance_to(self, now_s: float) -> None:
        self._device.advance_to(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        wire_log.debug("%.6f <- %s", now_s, data.hex(" "))
        self._device.receive(data, now_s)

    def read_output(self, now_s: float) -> bytes:
        out = self._device.read_output(now_s)
        if out:
            wire_log.debug("%.6f -> %s", now_s, out.hex(" "))
        return out

    def next_event_s(self) -> float | None:
        return self._device.next_event_s()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._device, name)


def logged(device: ByteDevice) -> ByteDevice:
    """``device`` itself unless graspio's debug log is on: no cost when it is off."""
    return LoggedDevice(device) if wire_log.isEnabledFor(logging.DEBUG) else device


def robotiq(args: argparse.Namespace, slave_ids: list[int]) -> ByteDevice:
    plant: GripperPlant = (
        NoObjectPlant() if args.object_mm is None else AnalyticGripperPlant(args.object_mm)
    )
    return robotiq_bus(
        {slave: args.model for slave in slave_ids},
        plant=plant,
        timing=args.timing,
        exceptions=args.exceptions,
        baud=args.baud,
        wire_timing=args.wire_timing,
        start_s=time.monotonic(),
    )


def barrett(args: argparse.Namespace) -> ByteDevice:
    bus = barrett_bus(
        firmware=args.firmware,
        tactile=not args.no_tactile,
        ft=not args.no_ft,
        timing=args.timing,
        start_s=time.monotonic(),
    )
    return SlcanDevice(bus)


def proximity(args: argparse.Namespace, now: float) -> ByteDevice:
    plant: ProximityPlant = (
        NoSurfacePlant() if args.surface_mm is None else PlanePlant(args.surface_mm, GREY)
    )
    return proximity_board(plant=plant, timing=args.timing, start_s=now, noise_seed=args.seed)


def tactile_pads_device(args: argparse.Namespace, now: float) -> ByteDevice:
    plant: ContactPlant = (
        NoContactPlant() if args.press_kpa is None else PatchContactPlant(args.press_kpa, 4.0)
    )
    return tactile_pads(
        pads=args.pads, plant=plant, timing=args.timing, start_s=now, noise_seed=args.seed
    )


def remodel_tactile_device(args: argparse.Namespace, now: float) -> ByteDevice:
    plant: TaxelPlant = (
        NoContactTaxelPlant() if args.press_kpa is None else UniformPressurePlant(args.press_kpa)
    )
    return remodel_tactile(plant=plant, timing=args.timing, start_s=now, seed=args.seed)


def _range_plant(args: argparse.Namespace) -> RangePlant:
    return NoTargetPlant() if args.target_mm is None else FixedTargetPlant(args.target_mm, GREY)


def remodel_proximity_device(args: argparse.Namespace, now: float) -> ByteDevice:
    return remodel_proximity(
        sensors=args.sensors,
        plant=_range_plant(args),
        timing=args.timing,
        start_s=now,
        seed=args.seed,
    )


def bridge(args: argparse.Namespace, now: float) -> ByteDevice:
    sensors = [parse_sensor_option(text) for text in args.vl6180x or ["0x29"]]
    return bridge_with_sensors(
        args.bridge,
        sensors,
        plant=_range_plant(args),
        timing=args.timing,
        start_s=now,
        seed=args.seed,
    )
