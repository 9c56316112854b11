"""``graspio emulate DEVICE``: serve an emulated device on a pseudo-terminal until signalled.

The port path is the first line of standard output; logs go to standard error. SIGINT or
SIGTERM stops the daemon, which removes its link (if ``--link`` made one) and exits 0.
"""

from __future__ import annotations

import argparse
import logging
import time
from typing import Any

from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.firmware.robotiq import robotiq_bus
from graspio.emulators.hosts.pty_host import PtyHost
from graspio.emulators.hosts.slcan_device import SlcanDevice
from graspio.emulators.plants import AnalyticGripperPlant, GripperPlant, NoObjectPlant
from graspio.protocols.robotiq import DEFAULT_BAUD, DEFAULT_SLAVE_ID, MODELS
from graspio.tools import emulate_sensors
from graspio.tools.console import stop_on_signals

log = logging.getLogger("graspio.emulate")


def add_parser(commands: Any) -> None:
    parser = commands.add_parser("emulate", help="serve an emulated device on a pty")
    devices = parser.add_subparsers(dest="device", required=True, metavar="DEVICE")
    robotiq = devices.add_parser("robotiq", help="Robotiq 2F-85 / 2F-140 / Hand-E on Modbus RTU")
    robotiq.add_argument("--model", choices=sorted(MODELS), default="2F-85")
    robotiq.add_argument(
        "--slave-id",
        type=int,
        action="append",
        metavar="N",
        help=f"a gripper at slave id N; repeat for several on one bus (default {DEFAULT_SLAVE_ID})",
    )
    robotiq.add_argument(
        "--object-mm",
        type=float,
        metavar="W",
        help="an object W mm wide held between the jaws (analytic plant); default: none",
    )
    robotiq.add_argument("--baud", type=int, default=DEFAULT_BAUD, help="line rate for wire timing")
    robotiq.add_argument(
        "--wire-timing",
        action="store_true",
        help="delay replies as an 8N1 line at --baud would",
    )
    robotiq.add_argument(
        "--exceptions",
        action="store_true",
        help="answer bad requests with Modbus exceptions (the gripper itself stays silent)",
    )
    add_common(robotiq)
    robotiq.set_defaults(run=run_robotiq)

    barrett = devices.add_parser(
        "barrett",
        help="Barrett BH8-280 hand, tactile pads and F/T sensor, as an SLCAN adapter on a pty",
    )
    barrett.add_argument(
        "--firmware", type=int, choices=(175, 142), default=175, help="hand pucks' VERS"
    )
    barrett.add_argument("--no-tactile", action="store_true", help="no tactile pads")
    barrett.add_argument("--no-ft", action="store_true", help="no F/T sensor on the bus")
    add_common(barrett)
    barrett.set_defaults(run=run_barrett)

    emulate_sensors.add_parsers(devices, add_common)


def add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--link", metavar="PATH", help="also make a symlink to the port at PATH")
    parser.add_argument(
        "--timing",
        choices=("reference", "fast"),
        default="reference",
        help="device durations as on the device (reference) or scaled down (fast)",
    )


def run_robotiq(args: argparse.Namespace) -> int:
    slave_ids = args.slave_id or [DEFAULT_SLAVE_ID]
    if len(set(slave_ids)) != len(slave_ids) or not all(1 <= s <= 247 for s in slave_ids):
        raise SystemExit("graspio emulate robotiq: slave ids must be distinct, in 1..247")
    plant: GripperPlant = (
        NoObjectPlant() if args.object_mm is None else AnalyticGripperPlant(args.object_mm)
    )
    device = robotiq_bus(
        {slave: args.model for slave in slave_ids},
        plant=plant,
        timing=args.timing,
        exceptions=args.exceptions,
        baud=args.baud,
        wire_timing=args.wire_timing,
        start_s=time.monotonic(),
    )
    log.info(
        "Robotiq %s at slave id(s) %s, %s timing%s",
        args.model,
        ", ".join(map(str, slave_ids)),
        args.timing,
        f", wire timing at {args.baud} baud" if args.wire_timing else "",
    )
    return serve(device, args.link)


def run_barrett(args: argparse.Namespace) -> int:
    bus = barrett_bus(
        firmware=args.firmware,
        tactile=not args.no_tactile,
        ft=not args.no_ft,
        timing=args.timing,
        start_s=time.monotonic(),
    )
    log.info(
        "Barrett BH8-280, firmware %d, tactile %s, F/T %s, %s timing; open it with "
        "can.Bus(interface='slcan', channel=PORT, sleep_after_open=0)",
        args.firmware,
        "off" if args.no_tactile else "on",
        "off" if args.no_ft else "on",
        args.timing,
    )
    return serve(SlcanDevice(bus), args.link)


def serve(device: Any, link: str | None) -> int:
    """Serve ``device`` on a pty until SIGINT/SIGTERM; print the port path first."""
    with stop_on_signals() as stop, PtyHost(device, link=link) as host:
        host.start()
        print(host.path if link is None else link, flush=True)
        log.info("serving on %s%s", host.path, f" (link {link})" if link else "")
        while not stop.wait(0.5):
            pass
    return 0
